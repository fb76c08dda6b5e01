//! Benchmarks (1)–(3) of docs/performance.md: the bare control law, the same sample through the C ABI of
//! the exported FMU, and the plant FMU's `fmi2DoStep`. `cargo bench --bench step`.

mod common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use fsmc::control::{Design, Fsmc};

const TS: f64 = 1e-3;

/// (1) one `Fsmc::step` for the paper's design (n = 2) and a 6-state design.
fn control_law(c: &mut Criterion) {
    let mut group = c.benchmark_group("control_law");
    for (n, design) in [(2, Design::paper_example()), (6, common::design_n6())] {
        let mut controller = Fsmc::new(&design);
        let x: Vec<f64> = (0..n).map(|i| 0.3 - 0.1 * i as f64).collect();
        let x_ref = vec![0.0; n];
        group.bench_function(format!("fsmc_step_n{n}"), |b| {
            b.iter(|| controller.step(black_box(&x), black_box(&x_ref), black_box(TS)))
        });
        assert!(controller.u().is_finite());
    }
    group.finish();
}

/// (2) `fmi2SetReal(x) + fmi2DoStep + fmi2GetReal(u, omega, sigma_hat, d_hat)` on the FSMC
/// library dlopen'ed from the exported FMU, through raw function pointers.
/// (3) the plant FMU's `fmi2DoStep` at 1 ms (the shipped `fmu/Plant.toml`; its internal step
/// sets the number of RK4 substeps), beside the bare `LinearPlant::advance` it wraps, built
/// from the same design file. With u = 0 the unstable plant's state
/// overflows after a few hundred simulated seconds; RK4 has no data-dependent branch and
/// SSE arithmetic on inf/NaN runs at full speed, so the cost per step is unaffected.
fn fmi_abi(c: &mut Criterion) {
    let fmus = common::export_fmus();
    let mut group = c.benchmark_group("fmi_abi");

    let mut sample = common::FsmcSample::new(&fmus.fsmc, TS);
    let x = [0.3, 0.2];
    group.bench_function("fsmc_set_step_get_n2", |b| {
        b.iter(|| {
            let status = sample.run(black_box(&x));
            debug_assert_eq!(status, 0);
            black_box(status);
            black_box(&sample.y);
        })
    });
    assert!(
        sample.y.iter().all(|v| v.is_finite()),
        "the FSMC diverged: {:?}",
        sample.y
    );
    drop(sample);

    let plant = common::RawInstance::new(&fmus.plant, &[]);
    let mut t = 0.0;
    group.bench_function("plant_do_step_1ms", |b| {
        b.iter(|| {
            // SAFETY: a live component.
            let status = unsafe { (plant.do_step)(plant.component, t, TS, 1) };
            black_box(status);
            t += TS;
        })
    });
    drop(plant);

    let mut bare = fsmc::models::DesignFile::load(&common::design_dir().join("Plant.toml"))
        .expect("Plant.toml")
        .as_plant()
        .expect("a plant design")
        .linear_plant()
        .expect("the paper's plant");
    println!(
        "plant: internal_step = {:e}, {} RK4 substeps per 1 ms step",
        bare.internal_step(),
        bare.substeps(TS).expect("1 ms is within WORK_BUDGET")
    );
    let mut t = 0.0;
    group.bench_function("plant_advance_1ms_bare", |b| {
        b.iter(|| {
            bare.advance(t, TS, black_box(0.0), 0.0)
                .expect("a step within WORK_BUDGET");
            t += TS;
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = control_law, fmi_abi
}
criterion_main!(benches);
