//! `fsmc sweep` on the small REMUS study (studies/remus_small.toml, 50 runs of the heading
//! loop through the shipped FMUs): the same table on 1 and 2 threads and from shards merged;
//! killed mid-way (SIGKILL) and resumed, with an incomplete last line, it equals the
//! uninterrupted table with no row lost or duplicated; the rows hold what an independent
//! run through the master gives; bad sweep files are refused with the file, the field and the
//! reason; outputs never overwrite inputs.

mod laws_support;

use fsmc::master::{Fmu, Options, Participant, parse_connection, run_jacobi};
use fsmc::sweep::{Study, layout};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// A fresh directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fsmc-sweep-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The shipped small study with its FMU paths pointing at the FMUs exported for this test
/// binary; `edit` changes its text.
fn small_study(dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("studies/remus_small.toml")).unwrap();
    let fmus = laws_support::shipped_fmu("FSMC_Heading")
        .parent()
        .unwrap()
        .to_path_buf();
    let text = text.replace("\"../target/fmu/", &format!("\"{}/", fmus.display()));
    let path = dir.join("study.toml");
    std::fs::write(&path, edit(text)).unwrap();
    path
}

fn fsmc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fsmc"))
        .args(args)
        .output()
        .unwrap()
}

fn sweep(study: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "sweep",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-progress",
    ];
    args.extend_from_slice(extra);
    let output = fsmc(&args);
    assert!(
        output.status.success(),
        "fsmc sweep failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The run indices of a journal or table, each once, and how many rows there were.
fn runs_of(text: &str) -> (BTreeSet<u64>, usize) {
    let rows: Vec<u64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    (rows.iter().copied().collect(), rows.len())
}

#[test]
fn the_same_table_on_one_and_two_threads_and_from_shards() {
    let dir = scratch("threads");
    let study = small_study(&dir, |t| t);
    let one = dir.join("one");
    let two = dir.join("two");
    sweep(&study, &one, &["--threads", "1"]);
    sweep(&study, &two, &["--threads", "2"]);
    let table = read(&one.join("table.csv"));
    assert_eq!(table, read(&two.join("table.csv")));
    let (runs, rows) = runs_of(&table);
    assert_eq!((runs.len(), rows), (50, 50));
    assert_eq!(runs, (0..50).collect());
    for file in [
        "summary.md",
        "histograms.svg",
        "envelope.svg",
        "worst_run.svg",
        "worst_run.csv",
    ] {
        assert!(one.join(file).is_file(), "{file}");
    }
    // Shards (as the Dask driver runs them) merged into a third directory: the same table.
    let (a, b, merged) = (dir.join("a"), dir.join("b"), dir.join("merged"));
    sweep(&study, &a, &["--runs", "0..17"]);
    sweep(&study, &b, &["--runs", "17..50", "--threads", "2"]);
    assert_eq!(runs_of(&read(&a.join("table.csv"))).0, (0..17).collect());
    let output = sweep(
        &study,
        &merged,
        &["--merge", a.to_str().unwrap(), b.to_str().unwrap()],
    );
    assert!(String::from_utf8_lossy(&output.stdout).contains("(0 computed now)"));
    assert_eq!(read(&merged.join("table.csv")), table);
    // A second start finds everything done and writes the same table.
    let output = sweep(&study, &one, &[]);
    assert!(String::from_utf8_lossy(&output.stdout).contains("(0 computed now)"));
    assert_eq!(read(&one.join("table.csv")), table);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_killed_study_resumes_without_losing_or_duplicating_rows() {
    let dir = scratch("kill");
    let study = small_study(&dir, |t| t);
    let whole = dir.join("whole");
    sweep(&study, &whole, &["--threads", "2"]);
    let expected = read(&whole.join("table.csv"));

    let out = dir.join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_fsmc"))
        .args([
            "sweep",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--no-progress",
            "--threads",
            "1",
        ])
        .spawn()
        .unwrap();
    let journal = out.join("runs.csv");
    let started = Instant::now();
    loop {
        let rows =
            std::fs::read_to_string(&journal).map_or(0, |t| t.lines().count().saturating_sub(1));
        if rows >= 8 {
            break;
        }
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "no rows after 2 min"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    // A second writer on the same directory is refused while the first one runs.
    let second = fsmc(&[
        "sweep",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-progress",
    ]);
    assert!(!second.status.success());
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert!(stderr.contains("another fsmc sweep"), "{stderr}");
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let (done, rows) = runs_of(&read(&journal));
    assert!(done.len() < 50, "the study finished before it was killed");
    assert_eq!(done.len(), rows, "duplicated rows in the journal");
    assert!(!out.join("table.csv").exists());
    // A writer killed in the middle of a line leaves an incomplete last line.
    let mut text = read(&journal);
    text.push_str("49,fsm");
    std::fs::write(&journal, text).unwrap();

    let output = sweep(&study, &out, &["--threads", "2"]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.contains(&format!("({} computed now)", 50 - done.len())),
        "{stdout}"
    );
    assert_eq!(read(&out.join("table.csv")), expected);
    let (runs, rows) = runs_of(&read(&journal));
    assert_eq!((runs.len(), rows), (50, 50), "journal: every run once");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn rows_hold_the_drawn_values_and_the_metrics_of_an_independent_run() {
    let dir = scratch("rows");
    // With the controller's B[2] scheduled on the surge speed.
    let path = small_study(&dir, |t| {
        t.replacen(
            "[[metric]]",
            "[[schedule]]\nvariable = \"FSMC_Heading.B[2]\"\non = \"RemusSteering.U\"\nreference = 1.5\npower = 2.0\n\n[[metric]]",
            1,
        )
    });
    let out = dir.join("out");
    sweep(&path, &out, &[]);
    let study = Study::load(&path).unwrap();
    let layout = layout(&study);
    let table = read(&out.join("table.csv"));
    let rows: Vec<_> = table
        .lines()
        .skip(1)
        .map(|l| layout.parse(l).unwrap())
        .collect();
    let column = |name: &str| layout.values.iter().position(|v| v == name).unwrap();
    let nominal = fsmc::control::remus::Coefficients::PRESTERO;
    for row in &rows {
        // The list varies fastest; the two runs of a sample share the drawn vehicle.
        assert_eq!(
            row.values[column("FSMC_Heading.law")],
            if row.run % 2 == 0 { "fsmc" } else { "smc" }
        );
        let value = |name: &str| row.values[column(name)].parse::<f64>().unwrap();
        assert!((1.0..=2.0).contains(&value("RemusSteering.U")));
        assert!(value("RemusSteering.psi0").abs() <= 45.0 * DEG);
        let factor = value("RemusSteering.Y_vv") / nominal.y_vv;
        assert!((0.8..=1.2).contains(&factor), "{factor}");
        if row.run % 2 == 1 {
            assert_eq!(row.values[1..], rows[row.run as usize - 1].values[1..]);
        }
    }
    // The draws spread over their ranges: of 25 uniform surge speeds, some in each half.
    let low = rows
        .iter()
        .filter(|r| r.values[column("RemusSteering.U")].parse::<f64>().unwrap() < 1.5)
        .count();
    assert!((10..=40).contains(&low), "{low} of 50 below 1.5 m/s");

    // Run 7 again through the master, its start values from the table, and its heading
    // metric computed here: max |psi| in degrees over 20-30 s.
    let row = &rows[7];
    let controller = Fmu::load(&study.participants[0].fmu).unwrap();
    let plant = Fmu::load(&study.participants[1].fmu).unwrap();
    let mut participants = [
        Participant {
            name: "FSMC_Heading".into(),
            fmu: &controller,
            parameters: Vec::new(),
        },
        Participant {
            name: "RemusSteering".into(),
            fmu: &plant,
            parameters: Vec::new(),
        },
    ];
    for (name, value) in [
        ("x_ref[3]", "0"),
        ("sample_period", "0.01"),
        ("k", "1"),
        ("delta_c", "0.2"),
    ] {
        participants[0].add_parameter(name, value).unwrap();
    }
    participants[0]
        .add_parameter("law", &row.values[0])
        .unwrap();
    // B[2] of the shipped design (fmu/FSMC_Heading.toml) times (U / 1.5)^2.
    let u = row.values[column("RemusSteering.U")]
        .parse::<f64>()
        .unwrap();
    let b2 = -1.595814071921281 * (u / 1.5) * (u / 1.5);
    participants[0]
        .add_parameter("B[2]", &format!("{b2:e}"))
        .unwrap();
    for (name, value) in [
        ("sway_force_frequency", "0.5"),
        ("yaw_moment_frequency", "1"),
    ] {
        participants[1].add_parameter(name, value).unwrap();
    }
    for (k, name) in layout.values.iter().enumerate().skip(1) {
        let variable = name.strip_prefix("RemusSteering.").unwrap();
        participants[1]
            .add_parameter(variable, &row.values[k])
            .unwrap();
    }
    let connections: Vec<_> = fsmc::report::AUV_CONNECTIONS
        .iter()
        .map(|c| parse_connection(c, &participants).unwrap())
        .collect();
    let run = run_jacobi(&participants, &connections, Options::new(0.0, 30.0, 0.01)).unwrap();
    let psi = run.column("RemusSteering.x[3]").unwrap();
    let worst = run
        .time()
        .iter()
        .zip(&psi)
        .filter(|(t, _)| **t >= 20.0)
        .map(|(_, p)| (p / DEG).abs())
        .fold(0.0, f64::max);
    let metric = row.metrics[layout
        .metrics
        .iter()
        .position(|m| m == "heading_error_deg")
        .unwrap()];
    assert!(
        (metric - worst).abs() <= 1e-12 * worst,
        "{metric} vs {worst}"
    );
    assert_eq!(row.pass, metric < 0.5 && row.metrics[2] <= 30.0);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The error `fsmc sweep` gives for a study edited by `edit`.
fn refused(dir: &Path, edit: impl Fn(String) -> String) -> String {
    let study = small_study(dir, edit);
    let output = fsmc(&[
        "sweep",
        study.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
        "--no-progress",
    ]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(
        stderr.contains(study.to_str().unwrap()),
        "names the file: {stderr}"
    );
    assert!(
        !dir.join("out").exists(),
        "nothing written for a refused study"
    );
    stderr
}

/// An edit of the small study and what its error must say.
type Case = (Box<dyn Fn(String) -> String>, &'static [&'static str]);

#[test]
fn bad_sweep_files_are_refused_with_the_file_the_field_and_the_reason() {
    let dir = scratch("bad");
    let cases: Vec<Case> = vec![
        (
            Box::new(|t| t.replace("variable = \"RemusSteering.U\"", "variable = \"Remus.U\"")),
            &[
                "vary[1].variable",
                "no participant named \"Remus\"",
                "FSMC_Heading, RemusSteering",
            ],
        ),
        (
            Box::new(|t| {
                t.replace(
                    "variable = \"RemusSteering.U\"",
                    "variable = \"RemusSteering.surge\"",
                )
            }),
            &["vary[1].variable", "\"surge\"", "no such variable"],
        ),
        (
            Box::new(|t| t.replace("sway_force_frequency = 0.5", "sway_frequency = 0.5")),
            &[
                "participant[1].parameters.\"sway_frequency\"",
                "no such variable",
            ],
        ),
        (
            Box::new(|t| t.replace("uniform = [1.0, 2.0]", "uniform = [2.0, 1.0]")),
            &[
                "vary[1].uniform",
                "[2e0, 1e0]",
                "the low end must be below the high end",
            ],
        ),
        (
            Box::new(|t| {
                t.replace(
                    "uniform = [1.0, 2.0]",
                    "normal = { mean = 1.5, sigma = 0.0 }",
                )
            }),
            &[
                "vary[1].normal.sigma",
                "the standard deviation must be positive",
            ],
        ),
        (
            Box::new(|t| t.replace("uniform = [1.0, 2.0]", "log_uniform = [0.0, 2.0]")),
            &["vary[1].log_uniform", "positive low end"],
        ),
        (
            Box::new(|t| {
                t.replace(
                    "variable = \"RemusSteering.rudder_applied\"\nkind",
                    "variable = \"RemusSteering.rudder_angle\"\nkind",
                )
            }),
            &[
                "metric[3].variable",
                "\"RemusSteering.rudder_angle\"",
                "no such variable",
                "x[1], x[2], x[3], rudder_applied",
            ],
        ),
        (
            Box::new(|t| {
                t.replace(
                    "variable = \"FSMC_Heading.u\"",
                    "variable = \"FSMC_Heading.k\"",
                )
            }),
            &["metric[2].variable", "not a Real output"],
        ),
        (
            Box::new(|t| t.replace("samples = 25", "samples = 0")),
            &["samples", "the study has no runs"],
        ),
        (
            Box::new(|t| {
                t.replacen(
                    "[[metric]]",
                    "[[schedule]]\nvariable = \"FSMC_Heading.B[2]\"\non = \"RemusSteering.speed\"\nreference = 1.5\npower = 2.0\n\n[[metric]]",
                    1,
                )
            }),
            &[
                "schedule[0].on",
                "\"RemusSteering.speed\" is not a [[vary]] variable",
            ],
        ),
        (
            Box::new(|t| t.replace("list = [\"fsmc\", \"smc\"]", "list = []")),
            &["vary[0].list", "an empty list gives no runs"],
        ),
        (
            Box::new(|t| t.replace("list = [\"fsmc\", \"smc\"]", "list = [\"fsmc\", \"pid\"]")),
            &["vary[0].list[1]", "\"pid\" is not an item"],
        ),
        (
            Box::new(|t| {
                t.replace(
                    "variable = \"RemusSteering.psi0\"",
                    "variable = \"FSMC_Heading.x[1]\"",
                )
            }),
            &["vary[2].variable", "connected input"],
        ),
        (
            Box::new(|t| t.replace("below = 0.5", "under = 0.5")),
            &["unknown field `under`"],
        ),
        (
            Box::new(|t| {
                t.replace(
                    "metric = \"heading_error_deg\"\nbelow",
                    "metric = \"heading\"\nbelow",
                )
            }),
            &["pass[0].metric", "\"heading\" is not a [[metric]]"],
        ),
        (
            Box::new(|t| t.replace("from = 20.0\nscale", "from = 40.0\nscale")),
            &["metric[0]", "window", "must lie in the run"],
        ),
    ];
    for (k, (edit, expected)) in cases.iter().enumerate() {
        let case = dir.join(k.to_string());
        std::fs::create_dir_all(&case).unwrap();
        let stderr = refused(&case, edit);
        for part in *expected {
            assert!(stderr.contains(part), "case {k}: {part:?} not in {stderr}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn outputs_never_overwrite_inputs_and_another_study_is_not_resumed() {
    let dir = scratch("inputs");
    // The sweep file is named like an output and lies in the output directory.
    let study = small_study(&dir, |t| t);
    let named_like_output = dir.join("summary.md");
    std::fs::copy(&study, &named_like_output).unwrap();
    let before = read(&named_like_output);
    let output = fsmc(&[
        "sweep",
        named_like_output.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--no-progress",
    ]);
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("summary.md"));
    assert_eq!(read(&named_like_output), before);

    // Rows of one study are not taken for another's.
    let out = dir.join("out");
    sweep(&study, &out, &["--runs", "0..4"]);
    let other = small_study(&dir, |t| t.replace("seed = 20", "seed = 21"));
    let output = fsmc(&[
        "sweep",
        other.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-progress",
    ]);
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("holds runs of another study"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A sweep over the FSMC + Plant loop, as an SSP (`system`) or as FMUs connected by name.
fn paper_study(dir: &Path, name: &str, system: &str) -> PathBuf {
    let text = format!(
        r#"stop = 2.0
step = 0.001
seed = 3
samples = 6
{system}

[[vary]]
variable = "Plant.x0[1]"
uniform = [-1.0, 1.0]

[[vary]]
variable = "Plant.d_amplitude"
uniform = [0.0, 1.0]

[[metric]]
name = "x1_final"
variable = "Plant.x[1]"
kind = "final"

[[metric]]
name = "u_max"
variable = "FSMC.u"
kind = "max_abs"
"#
    );
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_study_of_an_ssp_equals_the_study_of_its_fmus() {
    let dir = scratch("ssp");
    let shipped = laws_support::shipped();
    let fsmc_fmu = laws_support::shipped_fmu("FSMC");
    let plant_fmu = laws_support::shipped_fmu("Plant");
    let ssp = paper_study(
        &dir,
        "ssp.toml",
        &format!("ssp = {:?}", shipped.ssp.display().to_string()),
    );
    let fmus = paper_study(
        &dir,
        "fmus.toml",
        &format!(
            "\n[[participant]]\nname = \"FSMC\"\nfmu = {:?}\n\n[[participant]]\nname = \"Plant\"\nfmu = {:?}\n",
            fsmc_fmu.display().to_string(),
            plant_fmu.display().to_string()
        ),
    );
    sweep(&ssp, &dir.join("a"), &[]);
    sweep(&fmus, &dir.join("b"), &[]);
    let table = read(&dir.join("a/table.csv"));
    assert_eq!(table, read(&dir.join("b/table.csv")));
    assert_eq!(runs_of(&table).0, (0..6).collect());
    // Both: an SSP and participants.
    let both = paper_study(
        &dir,
        "both.toml",
        &format!(
            "ssp = {:?}\n\n[[participant]]\nname = \"FSMC\"\nfmu = {:?}\n",
            shipped.ssp.display().to_string(),
            fsmc_fmu.display().to_string()
        ),
    );
    let output = fsmc(&[
        "sweep",
        both.to_str().unwrap(),
        "--out",
        dir.join("c").to_str().unwrap(),
    ]);
    assert!(!output.status.success());
    assert!(
        String::from_utf8_lossy(&output.stderr)
            .contains("ssp: give the system either as an SSP file")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
