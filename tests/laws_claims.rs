//! The paper's claims as tests over the real FMUs through the project's master (FSMC.fmu with
//! its `law` enumeration set by fmi2SetInteger, Plant.fmu, Jacobi coupling, 0 to 10 s):
//!
//! * chattering: at h = 1 ms and d = cos 2t, TV(u)/s on 5–10 s of the classic SMC is at least
//!   100 times that of the FSMC (measured: 113×; 186× for d = 0), and the FSMC's TV(u)/s is
//!   within 10 % of δ = 16.08 (measured 15.4 and 16.1);
//! * robustness: from all 80 starts of the 9×9 grid on [−2, 2]² (origin left out), d = cos 2t,
//!   h = 1 ms, the FSMC brings |x| below 0.05 and keeps it there;
//! * the reduced report (one step, 3×3 grid) writes its table and figures;
//! * the master sets Enumeration parameters with fmi2SetInteger and refuses non-integers.

mod laws_support;

use fsmc::control::Law;
use fsmc::master::{Fmu, Options, Participant, connect_by_name, run_jacobi};
use fsmc::metrics::{self, WINDOW};
use fsmc::report::{Case, ReportRequest, grid_starts, run_cases, run_report};
use laws_support::{COS_2T, fmus, run};

const DELTA: f64 = 16.08;

fn tv(s: &fsmc::report::CaseSignals) -> f64 {
    metrics::total_variation_per_second(&s.time, &s.u, WINDOW.0, WINDOW.1).unwrap()
}

#[test]
fn classic_smc_chatters_at_least_100_times_more_than_the_fsmc() {
    for d in [fsmc::report::DISTURBANCES[0], COS_2T] {
        let fsmc = run(Law::Fsmc, d, 1e-3, None);
        let smc = run(Law::Smc, d, 1e-3, None);
        let (tv_fsmc, tv_smc) = (tv(&fsmc), tv(&smc));
        println!(
            "{}: TV(u)/s fsmc {tv_fsmc:.3}, smc {tv_smc:.1}, ratio {:.1}",
            d.label,
            tv_smc / tv_fsmc
        );
        assert!(
            tv_smc >= 100.0 * tv_fsmc,
            "{}: TV(u)/s smc {tv_smc} < 100 x fsmc {tv_fsmc}",
            d.label
        );
        assert!(
            (tv_fsmc / DELTA - 1.0).abs() <= 0.1,
            "{}: FSMC TV(u)/s = {tv_fsmc}, not within 10 % of delta = {DELTA}",
            d.label
        );
        // The high-frequency content tells the same story.
        let hf = |s: &fsmc::report::CaseSignals| {
            metrics::high_frequency_rms(&s.time, &s.u, WINDOW.0, WINDOW.1, 20.0).unwrap()
        };
        assert!(hf(&smc) >= 100.0 * hf(&fsmc), "{}", d.label);
    }
}

#[test]
fn all_80_grid_starts_reach_the_005_ball() {
    let (controller, plant) = fmus();
    let cases: Vec<Case> = grid_starts(9)
        .into_iter()
        .map(|x0| Case {
            law: Law::Fsmc,
            disturbance: Some(COS_2T),
            step: 1e-3,
            x0: Some(x0),
        })
        .collect();
    assert_eq!(cases.len(), 80);
    let results = run_cases(controller, plant, &cases, 10.0, false).unwrap();
    let mut latest: f64 = 0.0;
    for r in &results {
        // The plant really started where the grid says.
        let (a, b) = r.case.x0.unwrap();
        assert_eq!((r.signals.states[0][0], r.signals.states[1][0]), (a, b));
        let settle = r.metrics.settle_005;
        assert!(
            settle.is_some(),
            "start {:?} never keeps |x| < 0.05",
            r.case.x0
        );
        latest = latest.max(settle.unwrap());
    }
    println!("latest |x| < 0.05 over the grid: {latest:.3} s");
}

#[test]
fn reduced_report_writes_table_and_figures() {
    let (controller, plant) = fmus();
    let out = std::env::temp_dir().join(format!("fsmc-report-test-{}", std::process::id()));
    let request = ReportRequest {
        steps: vec![1e-3],
        grid: 3,
        progress: false,
        ..ReportRequest::full(controller.clone(), plant.clone(), out.clone())
    };
    let report = run_report(&request).unwrap();
    assert_eq!(report.cases.len(), 3 * Law::ALL.len());
    assert_eq!(report.grid.len(), 8);
    let table = std::fs::read_to_string(&report.table).unwrap();
    for law in Law::ALL {
        assert!(table.contains(&format!("| {} |", law.name())), "{law}");
    }
    assert!(table.contains("d = 0.9 sin 628t"));
    for name in [
        "phase_plane.svg",
        "fsmc_cos2t.svg",
        "laws_u_1ms.svg",
        "grid_phase.svg",
    ] {
        let path = out.join(name);
        assert!(path.is_file(), "{name} missing");
        assert!(table.contains(name), "{name} not linked from the table");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn master_sets_the_law_with_set_integer() {
    let (controller, plant) = fmus();
    let (c, p) = (Fmu::load(controller).unwrap(), Fmu::load(plant).unwrap());
    let run = |law: f64| {
        let participants = [
            Participant {
                name: "FSMC".into(),
                fmu: &c,
                parameters: vec![("law".into(), law)],
            },
            Participant {
                name: "Plant".into(),
                fmu: &p,
                parameters: vec![],
            },
        ];
        run_jacobi(
            &participants,
            &connect_by_name(&participants),
            Options::new(0.0, 0.01, 1e-3),
        )
    };
    // smc at t = 0, x = (1, 1): s = 2, u = -(3 + 2*2 + 1.5) = -8.5, recorded and applied.
    let smc = run(2.0).unwrap();
    assert_eq!(smc.column("FSMC.u").unwrap()[0], -8.5);
    assert_eq!(run(1.0).unwrap().column("FSMC.u").unwrap()[0], 0.0);
    let error = run(2.5).unwrap_err().to_string();
    assert!(
        error.contains("law") && error.contains("not an integer"),
        "{error}"
    );
    let error = run(9.0).unwrap_err().to_string();
    assert!(error.contains("fmi2SetInteger"), "{error}");
}
