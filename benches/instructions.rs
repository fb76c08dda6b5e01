//! A fixed-work driver for instruction counts under callgrind (the trustworthy ratio on a
//! loaded machine): runs CASE N times after the setup. The cost of one iteration is the
//! difference of the totals for 2N and N, divided by N (setup cancels):
//!
//! ```text
//! cargo bench --no-run --bench instructions
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/deps/instructions-* CASE N
//! ```
//!
//! `benches/callgrind.sh` does this for every case. Without arguments (as `cargo bench`
//! runs it) it runs every case once, as a smoke test.
//! CASE: law2, law6 (`Fsmc::step`), abi2 (FSMC `fmi2SetReal + fmi2DoStep + fmi2GetReal`),
//! plant_abi (Plant `fmi2DoStep` 1 ms), plant_bare (`LinearPlant::advance` 1 ms), master (the
//! paper's closed loop, 10 s at 1 ms, in `run_jacobi`: divide by 10 000 for a step).

mod common;

use std::hint::black_box;

use fsmc::control::{Design, Fsmc};

const TS: f64 = 1e-3;

fn law(design: &Design, n_iter: u64) {
    let n = design.order();
    let mut controller = Fsmc::new(design);
    let x: Vec<f64> = (0..n).map(|i| 0.3 - 0.1 * i as f64).collect();
    let x_ref = vec![0.0; n];
    for _ in 0..n_iter {
        black_box(controller.step(black_box(&x), black_box(&x_ref), black_box(TS)));
    }
}

fn run(case: &str, n_iter: u64, fmus: &common::ExportedFmus) {
    match case {
        "law2" => law(&Design::paper_example(), n_iter),
        "law6" => law(&common::design_n6(), n_iter),
        "abi2" => {
            let mut sample = common::FsmcSample::new(&fmus.fsmc, TS);
            let x = [0.3, 0.2];
            for _ in 0..n_iter {
                black_box(sample.run(black_box(&x)));
                black_box(&sample.y);
            }
        }
        "plant_abi" => {
            let plant = common::RawInstance::new(&fmus.plant, &[]);
            let mut t = 0.0;
            for _ in 0..n_iter {
                // SAFETY: a live component.
                black_box(unsafe { (plant.do_step)(plant.component, t, TS, 1) });
                t += TS;
            }
        }
        "plant_bare" => {
            let design = fsmc::models::DesignFile::load(&common::design_dir().join("Plant.toml"))
                .expect("Plant.toml");
            let mut plant = design
                .as_plant()
                .and_then(|d| d.linear_plant().ok())
                .expect("the paper's plant");
            let mut t = 0.0;
            for _ in 0..n_iter {
                plant
                    .advance(t, TS, black_box(0.0), 0.0)
                    .expect("a step within WORK_BUDGET");
                t += TS;
            }
            black_box(plant.state());
        }
        "master" => {
            let fsmc = fsmc::master::Fmu::load(&fmus.fsmc).expect("FSMC.fmu");
            let plant = fsmc::master::Fmu::load(&fmus.plant).expect("Plant.fmu");
            for _ in 0..n_iter {
                black_box(common::closed_loop(&fsmc, &plant, None));
            }
        }
        other => panic!("unknown case {other}"),
    }
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let fmus = common::export_fmus();
    match args.as_slice() {
        [case, n] => run(case, n.parse().expect("N"), &fmus),
        _ => {
            for case in ["law2", "law6", "abi2", "plant_abi", "plant_bare"] {
                run(case, 1000, &fmus);
            }
            println!("instructions: all cases ran (use valgrind --tool=callgrind, see the source)");
        }
    }
}
