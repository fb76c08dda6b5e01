//! No heap allocation per communication step in the master: the paper's closed loop in
//! `run_jacobi` over 1 s and over 10 s at 1 ms (1 000 and 10 000 steps) makes the same number
//! of allocations, so none of them is per step (the trajectory is one flat buffer reserved
//! before the loop). A counting global allocator counts the allocations on this test's
//! thread; the FMUs are dlopen'ed copies of `libfsmc.so` with their own allocator, so only
//! the master's allocations are counted (the FMUs' side is `tests/no_alloc.rs`). The same
//! holds with a chosen set of recorded variables and an output interval of 10 steps.

use fsmc::master::{Fmu, Options, Participant, connect_by_name, run_jacobi};
use fsmc::models::DesignFile;

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

fn exported(name: &str, dir: &std::path::Path) -> Fmu {
    let design = DesignFile::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("fmu/{name}.toml")),
    )
    .expect("design file");
    let library = fsmc::export::find_library().expect("libfsmc.so beside the test binary");
    let path = dir.join(format!("{name}.fmu"));
    fsmc::export::export_fmu(&design, &library, &path).expect("export");
    Fmu::load(&path).expect("load the exported FMU")
}

#[test]
fn the_master_does_not_allocate_per_step() {
    let dir = std::env::temp_dir().join(format!("fsmc-master-no-alloc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The counter works: a Vec allocates.
    assert_eq!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))), 1);
    let fsmc = exported("FSMC", &dir);
    let plant = exported("Plant", &dir);
    let participants = [
        Participant {
            name: "FSMC".into(),
            fmu: &fsmc,
            parameters: Vec::new(),
        },
        Participant {
            name: "Plant".into(),
            fmu: &plant,
            parameters: Vec::new(),
        },
    ];
    let connections = connect_by_name(&participants);
    // Every output at every step, or (`chosen`) two variables every 10 steps.
    let run_with = |stop: f64, chosen: bool| {
        let mut rows = 0;
        let count = allocations(|| {
            let mut options = Options::new(0.0, stop, 1e-3);
            if chosen {
                options.record = Some(vec!["Plant.x[1]".into(), "FSMC.u".into()]);
                options.output_interval = Some(1e-2);
            }
            let trajectory = run_jacobi(&participants, &connections, options).expect("closed loop");
            rows = trajectory.len();
            drop(trajectory);
        });
        (count, rows)
    };
    let run = |stop: f64| run_with(stop, false);
    // A first run for whatever is allocated once per process (e.g. lazily initialised
    // statics), then the two that are compared.
    let _ = run(0.01);
    let (short, short_rows) = run(1.0);
    let (long, long_rows) = run(10.0);
    let (short_chosen, short_chosen_rows) = run_with(1.0, true);
    let (long_chosen, long_chosen_rows) = run_with(10.0, true);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!((short_rows, long_rows), (1_001, 10_001));
    assert_eq!((short_chosen_rows, long_chosen_rows), (101, 1_001));
    assert_eq!(
        long_chosen, short_chosen,
        "with chosen variables at an output interval: allocations of a run of 10 000 steps ({long_chosen}) and of 1 000 steps ({short_chosen})"
    );
    assert!(short > 0, "a run allocates its setup and its trajectory");
    assert_eq!(
        long, short,
        "allocations of a run of 10 000 steps ({long}) and of 1 000 steps ({short}): the difference is per-step allocation"
    );
}
