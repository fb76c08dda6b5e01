//! How the cost per step grows with the order n (2, 6, 20, 50; `benches/common/order_n.rs`):
//! `Fsmc::step`, the FSMC FMU's sample (`fmi2SetReal` x + `fmi2DoStep` + `fmi2GetReal`), the
//! plant's exact step (`LinearPlant::advance`) and the RK4 step it replaced, the Plant FMU's
//! step (set u + `fmi2DoStep` + get x, d) and the closed loop in the project's master.
//!
//! `cargo bench --bench cost_curves [-- ROUNDS]` (default 15 rounds). Every round runs one
//! burst of every case at every n, one after the other, so that all cases see the same
//! machine; it prints the fastest and the median burst per step and writes
//! `target/cost-curves/cost_curves.csv` and `cost_curves.svg` (the medians, log scale). The
//! instruction counts of the same cases, which do not depend on the load, come from
//! `bash benches/cost_curves.sh`.

mod common;

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use common::order_n::{self, ORDERS};
use fsmc::control::Fsmc;
use fsmc::plot::{XyPanel, xy_panels};

const TS: f64 = 1e-3;

const CASES: [(&str, &str); 6] = [
    ("law", "Fsmc::step"),
    ("fmu", "FSMC.fmu sample (set x, fmi2DoStep, get)"),
    ("plant", "LinearPlant::advance (exact)"),
    ("plant_rk4", "LinearPlant::advance_rk4 (1 substep)"),
    ("plant_fmu", "Plant.fmu step (set u, fmi2DoStep, get x, d)"),
    ("master", "closed loop in the master, per step"),
];

/// The state of one case at one n, kept across rounds (the FMUs stay instantiated).
enum Runner {
    Law(Fsmc, Vec<f64>, Vec<f64>),
    Fmu(order_n::FsmcSampleN, Vec<f64>),
    Plant(fsmc::control::LinearPlant, f64, bool),
    PlantFmu(order_n::PlantStepN),
    // Boxed: two loaded FMUs would make every variant as large as this one.
    Master(Box<(fsmc::master::Fmu, fsmc::master::Fmu)>, usize),
}

impl Runner {
    /// Runs a burst and returns the time per step in ns.
    fn burst(&mut self) -> f64 {
        let start = Instant::now();
        let steps = match self {
            Runner::Law(c, x, x_ref) => {
                for _ in 0..BURST {
                    black_box(c.step(black_box(x), black_box(x_ref), black_box(TS)));
                }
                BURST
            }
            Runner::Fmu(s, x) => {
                for _ in 0..BURST {
                    let status = s.run(black_box(x));
                    assert_eq!(status, 0);
                }
                BURST
            }
            Runner::Plant(p, t, exact) => {
                for _ in 0..BURST {
                    let u = black_box(0.1);
                    if *exact {
                        p.advance(*t, TS, u, 0.0).expect("a finite step");
                    } else {
                        p.advance_rk4(*t, TS, u, 0.0).expect("within the budget");
                    }
                    *t += TS;
                }
                black_box(p.state());
                BURST
            }
            Runner::PlantFmu(s) => {
                for _ in 0..BURST {
                    let status = s.run(black_box(0.1));
                    assert_eq!(status, 0);
                }
                BURST
            }
            Runner::Master(fmus, n) => {
                let (fsmc, plant) = &**fmus;
                let end = order_n::closed_loop(fsmc, plant, *n);
                // Only sigma = C x is regulated (one input for n states): the states stay
                // bounded, not all at 0.
                assert!(
                    end.is_finite() && end < 10.0,
                    "the order-{n} loop: |x| = {end:e}"
                );
                10_000
            }
        };
        start.elapsed().as_secs_f64() * 1e9 / steps as f64
    }
}

const BURST: usize = 2000;

fn main() {
    let rounds: usize = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with("--"))
        .map(|a| a.parse().expect("ROUNDS"))
        .unwrap_or(15);
    let dir = std::env::temp_dir().join(format!("fsmc-cost-curves-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary directory");
    let mut runners: Vec<(usize, usize, Runner)> = Vec::new();
    for n in ORDERS {
        let (fsmc_path, plant_path) = order_n::export(n, &dir);
        let x: Vec<f64> = (0..n).map(|i| 0.3 - 0.01 * i as f64).collect();
        for (c, (case, _)) in CASES.iter().enumerate() {
            let runner = match *case {
                "law" => Runner::Law(Fsmc::new(&order_n::design(n)), x.clone(), vec![0.0; n]),
                "fmu" => Runner::Fmu(order_n::FsmcSampleN::new(&fsmc_path, n, TS), x.clone()),
                "plant" => Runner::Plant(order_n::linear_plant(n), 0.0, true),
                "plant_rk4" => Runner::Plant(order_n::linear_plant(n), 0.0, false),
                "plant_fmu" => Runner::PlantFmu(order_n::PlantStepN::new(&plant_path, n, TS)),
                _ => Runner::Master(
                    Box::new((
                        fsmc::master::Fmu::load(&fsmc_path).expect("FSMC_n.fmu"),
                        fsmc::master::Fmu::load(&plant_path).expect("Plant_n.fmu"),
                    )),
                    n,
                ),
            };
            runners.push((n, c, runner));
        }
    }
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); runners.len()];
    for round in 0..rounds {
        for (k, (_, _, runner)) in runners.iter_mut().enumerate() {
            times[k].push(runner.burst());
        }
        eprint!("\rcost_curves: round {}/{rounds}", round + 1);
    }
    eprintln!();
    let _ = std::fs::remove_dir_all(&dir);

    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/cost-curves");
    std::fs::create_dir_all(&out).expect("target/cost-curves");
    let mut csv = String::from("case,n,fastest_ns,median_ns\n");
    let mut medians = vec![vec![0.0; ORDERS.len()]; CASES.len()];
    println!(
        "{:<12} {:>4} {:>14} {:>14}",
        "case", "n", "fastest ns", "median ns"
    );
    for (k, (n, c, _)) in runners.iter().enumerate() {
        let mut t = times[k].clone();
        t.sort_by(f64::total_cmp);
        let (fastest, median) = (t[0], t[t.len() / 2]);
        let case = CASES[*c].0;
        println!("{case:<12} {n:>4} {fastest:>14.1} {median:>14.1}");
        csv.push_str(&format!("{case},{n},{fastest:.1},{median:.1}\n"));
        let i = ORDERS.iter().position(|m| m == n).expect("an order");
        medians[*c][i] = median;
    }
    std::fs::write(out.join("cost_curves.csv"), csv).expect("cost_curves.csv");
    let xs: Vec<f64> = ORDERS.iter().map(|&n| n as f64).collect();
    let logs: Vec<Vec<f64>> = medians
        .iter()
        .map(|m| m.iter().map(|v| v.log10()).collect())
        .collect();
    let curves = CASES
        .iter()
        .zip(&logs)
        .map(|((_, label), ys)| (label.to_string(), &xs[..], &ys[..]))
        .collect();
    let panel = XyPanel {
        title: "time per step against the order n (median burst)",
        x_label: "n (states)",
        y_label: "log10(ns per step)",
        curves,
        lines: Vec::new(),
        stride: 1,
    };
    let svg = out.join("cost_curves.svg");
    xy_panels(&svg, "Cost per step against n", &[panel], 1).expect("cost_curves.svg");
    println!("wrote {} and cost_curves.csv", svg.display());
}
