//! Benchmark (6) of issue 6: the 81-start grid sweep (9×9 grid of the plant's `x0` in
//! `[−2, 2]²`, each a 10 s, 1 ms closed loop through the master) on 1 and 2 threads (rayon
//! pools). A plain bench binary rather than criterion: on a shared 2-core machine the useful
//! figure is the *minimum* wall time over repeated, interleaved runs, and the ratio of the
//! minima. `cargo bench --bench sweep [-- REPEATS]` (default 5).

mod common;

use std::time::Instant;

use fsmc::master::Fmu;
use rayon::prelude::*;

fn sweep(pool: &rayon::ThreadPool, fsmc: &Fmu, plant: &Fmu, grid: &[[f64; 2]]) -> Vec<[f64; 2]> {
    pool.install(|| {
        grid.par_iter()
            .map(|&x0| common::closed_loop(fsmc, plant, Some(x0)))
            .collect()
    })
}

/// CPU seconds (user + system) of this process so far, from /proc/self/stat (clock ticks of
/// 10 ms): with other jobs on the machine, CPU time shows whether the 2-thread run did the
/// same work as the 1-thread run and only waited for a core.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit_once(')').map(|(_, r)| r).unwrap_or("");
    let fields: Vec<f64> = rest
        .split_whitespace()
        .map(|f| f.parse().unwrap_or(0.0))
        .collect();
    if fields.len() > 12 {
        (fields[11] + fields[12]) / 100.0
    } else {
        f64::NAN
    }
}

fn main() {
    // `cargo bench` passes `--bench`; the optional number is the repeat count.
    let repeats: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(5);
    let fmus = common::export_fmus();
    let fsmc = Fmu::load(&fmus.fsmc).expect("FSMC.fmu");
    let plant = Fmu::load(&fmus.plant).expect("Plant.fmu");
    let grid = common::grid();
    assert_eq!(grid.len(), 81);
    let pools: Vec<(usize, rayon::ThreadPool)> = [1, 2]
        .into_iter()
        .map(|n| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .expect("thread pool");
            (n, pool)
        })
        .collect();
    // Warm-up, and a check that both give the same results.
    let reference = sweep(&pools[0].1, &fsmc, &plant, &grid);
    assert_eq!(sweep(&pools[1].1, &fsmc, &plant, &grid), reference);
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); pools.len()];
    let mut cpu: Vec<Vec<f64>> = vec![Vec::new(); pools.len()];
    for _ in 0..repeats {
        for (k, (_, pool)) in pools.iter().enumerate() {
            let (start, cpu_start) = (Instant::now(), cpu_seconds());
            let result = sweep(pool, &fsmc, &plant, &grid);
            times[k].push(start.elapsed().as_secs_f64());
            cpu[k].push(cpu_seconds() - cpu_start);
            assert_eq!(result.len(), 81);
        }
    }
    let mut minima = Vec::new();
    for (((threads, _), t), c) in pools.iter().zip(&mut times).zip(&mut cpu) {
        t.sort_by(f64::total_cmp);
        c.sort_by(f64::total_cmp);
        let min = t[0];
        let median = t[t.len() / 2];
        minima.push(min);
        println!(
            "sweep_81x10s threads={threads}: min {:.3} s, median {:.3} s, {:.2} ms per run (min), CPU {:.2} s (min), all {:?}",
            min,
            median,
            1e3 * min / 81.0,
            c[0],
            t.iter()
                .map(|v| (v * 1e3).round() / 1e3)
                .collect::<Vec<_>>()
        );
    }
    println!(
        "scaling 1 -> 2 threads: {:.2}x (ratio of minima over {repeats} interleaved repeats)",
        minima[0] / minima[1]
    );
}
