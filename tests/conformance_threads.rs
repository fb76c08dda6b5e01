//! 1000 instances (500 FSMC + Plant closed loops) across 8 threads, each loop running 1 s at
//! 1 ms, give results bit-identical to a single-threaded run: the FMU has no shared mutable
//! state and touches no process state.

mod common;

use common::*;

const LOOPS: usize = 500;
const THREADS: usize = 8;
const STEPS: usize = 1000;
const H: f64 = 1e-3;

/// The loop with index `k`: a different set point per loop so that no two loops are equal
/// and a mix-up between instances would show.
fn run_loop(fsmc: &Fixture, plant: &Fixture, k: usize) -> Vec<Row> {
    let mut ctrl = fsmc.instantiate(&format!("FSMC{k}"));
    let mut p = plant.instantiate(&format!("Plant{k}"));
    assert_eq!(ctrl.setup(0.0), OK);
    assert_eq!(p.setup(0.0), OK);
    assert_eq!(ctrl.enter(), OK);
    assert_eq!(p.enter(), OK);
    assert_eq!(ctrl.exit(), OK);
    assert_eq!(p.exit(), OK);
    let x_ref = fsmc.vr("x_ref[1]");
    assert_eq!(ctrl.set(&[x_ref], &[(k % 17) as f64 * 0.05]), OK);
    let mut lp = Loop::from_instances(fsmc, plant, ctrl, p);
    let rows = lp.run(0, STEPS, H);
    // Keep the last row and a few in between: enough to compare, little to hold.
    rows.into_iter().step_by(100).collect()
}

#[test]
fn thousand_instances_on_eight_threads_match_one_thread() {
    let fsmc = Fixture::new("FSMC");
    let plant = Fixture::new("Plant");
    let serial: Vec<Vec<Row>> = (0..LOOPS).map(|k| run_loop(&fsmc, &plant, k)).collect();
    let parallel: Vec<Vec<Row>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..THREADS)
            .map(|t| {
                let (fsmc, plant) = (&fsmc, &plant);
                scope.spawn(move || {
                    (t..LOOPS)
                        .step_by(THREADS)
                        .map(|k| (k, run_loop(fsmc, plant, k)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        let mut all: Vec<(usize, Vec<Row>)> = handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect();
        all.sort_by_key(|(k, _)| *k);
        all.into_iter().map(|(_, rows)| rows).collect()
    });
    assert_eq!(parallel.len(), LOOPS);
    for k in 0..LOOPS {
        assert_bit_identical(&serial[k], &parallel[k], &format!("loop {k}"));
    }
    // Different set points really gave different runs.
    assert_ne!(serial[0].last(), serial[1].last());
}

/// Twenty loops alive at once in one thread, interleaved step by step: each still
/// equals its own run alone.
#[test]
fn interleaved_instances_do_not_interfere() {
    let fsmc = Fixture::new("FSMC");
    let plant = Fixture::new("Plant");
    let n = 20;
    let alone: Vec<Vec<Row>> = (0..n).map(|k| run_loop(&fsmc, &plant, k)).collect();
    let mut loops: Vec<Loop> = (0..n)
        .map(|k| {
            let mut lp = Loop::new(&fsmc, &plant);
            let x_ref = fsmc.vr("x_ref[1]");
            assert_eq!(lp.ctrl.set(&[x_ref], &[(k % 17) as f64 * 0.05]), OK);
            lp
        })
        .collect();
    let mut rows: Vec<Vec<Row>> = vec![Vec::new(); n];
    for s in 0..STEPS {
        let t = s as f64 * H;
        for (k, lp) in loops.iter_mut().enumerate() {
            let row = lp.exchange(t);
            if s % 100 == 0 {
                rows[k].push(row);
            }
            lp.step(t, H);
        }
    }
    for k in 0..n {
        assert_bit_identical(&alone[k], &rows[k], &format!("interleaved loop {k}"));
    }
}
