//! The shipped heading autopilot `fmu/FSMC_Heading.toml` against the plant it was designed for:
//! its A, B against a numerical Jacobian of the nonlinear model, its zeros against the
//! closed-form ones, and the actuator-limit option of the controller.

use fsmc::control::Fsmc;
use fsmc::control::remus::{SteeringParameters, SteeringPlant};
use fsmc::models::{DesignFile, Kind};
use nalgebra::Matrix3;
use std::path::Path;

const DEG: f64 = std::f64::consts::PI / 180.0;

fn shipped(name: &str) -> DesignFile {
    DesignFile::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("fmu").join(name)).unwrap()
}

#[test]
fn heading_design_is_the_linearisation_at_1_5_m_s() {
    let design = shipped("FSMC_Heading.toml")
        .as_fsmc()
        .unwrap()
        .controller_design()
        .unwrap();
    let plant = SteeringPlant::new(SteeringParameters::DEFAULT).unwrap();
    assert_eq!(plant.parameters().surge_speed, 1.5);
    // Central differences with a tiny step (v|v| has zero slope at 0, its difference is h).
    let h = 1e-9;
    let mut a = Matrix3::zeros();
    for j in 0..3 {
        let (mut xp, mut xm) = ([0.0; 3], [0.0; 3]);
        xp[j] = h;
        xm[j] = -h;
        let (fp, fm) = (plant.rate(0.0, xp, 0.0), plant.rate(0.0, xm, 0.0));
        for i in 0..3 {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let (fp, fm) = (plant.rate(0.0, [0.0; 3], h), plant.rate(0.0, [0.0; 3], -h));
    for i in 0..3 {
        let b = (fp[i] - fm[i]) / (2.0 * h);
        assert!((design.b()[i] - b).abs() < 1e-6, "B[{i}]");
        for j in 0..3 {
            assert!((design.a()[(i, j)] - a[(i, j)]).abs() < 1e-6, "A[{i},{j}]");
        }
    }
}

#[test]
fn heading_surface_has_positive_cb_and_the_intended_zeros() {
    let design = shipped("FSMC_Heading.toml")
        .as_fsmc()
        .unwrap()
        .controller_design()
        .unwrap();
    let (a, b, c) = (design.a(), design.b(), design.c());
    assert!(design.cb() > 0.0, "CB = {}", design.cb());
    assert!(
        (design.cb() + b[1]).abs() < 1e-12,
        "C = [0, -1, -0.4] gives CB = -B[2]"
    );
    // With C = [0, c2, c3] the numerator of C (sI - A)^-1 B factors as (b2 s + a21 b1 - a11 b2)
    // (c2 s + c3): zeros at a11 - a21 b1 / b2 (the sway dynamics) and -c3/c2 (the heading).
    assert_eq!(c[0], 0.0);
    let sway_zero = a[(0, 0)] - a[(1, 0)] * b[0] / b[1];
    let heading_zero = -c[2] / c[1];
    let mut expected = [sway_zero, heading_zero];
    expected.sort_by(f64::total_cmp);
    let mut zeros: Vec<f64> = design
        .zeros()
        .iter()
        .map(|z| {
            assert!(z.im.abs() < 1e-9, "real zeros: {z}");
            z.re
        })
        .collect();
    zeros.sort_by(f64::total_cmp);
    println!("FSMC_Heading zeros: {zeros:?}, CB = {}", design.cb());
    for (z, e) in zeros.iter().zip(expected) {
        assert!((z - e).abs() < 1e-9, "{zeros:?} vs {expected:?}");
    }
    assert!(zeros.iter().all(|z| *z < -0.3), "{zeros:?}");
    // The estimator at the shipped 10 ms sample period is stable and smooth.
    let ts = shipped("FSMC_Heading.toml")
        .as_fsmc()
        .unwrap()
        .sample_period();
    assert_eq!(ts, 0.01);
    assert_eq!(design.check_sample_period(ts), Ok(None));
    // The switching part of the rudder rate, delta/CB, stays below the plant's rate limit.
    let rate_limit = shipped("RemusSteering.toml")
        .as_remus()
        .unwrap()
        .remus_parameters()
        .unwrap()
        .rate_limit;
    assert!(design.gains().delta / design.cb() < 0.5 * rate_limit);
}

#[test]
fn shipped_designs_load_with_their_kinds() {
    let plant = shipped("RemusSteering.toml");
    assert_eq!(plant.kind(), Kind::Remus);
    assert_eq!(plant.model_identifier(), "RemusSteering");
    let p = plant.as_remus().unwrap().remus_parameters().unwrap();
    assert!((p.rudder_limit - 30.0 * DEG).abs() < 1e-15);
    assert!((p.x0[2] - 20.0 * DEG).abs() < 1e-15);
    let heading = shipped("FSMC_Heading.toml");
    assert_eq!(
        heading.as_fsmc().unwrap().controller_limits().unwrap(),
        (-30.0 * DEG, 30.0 * DEG)
    );
    // The normalised TOML (what goes into the FMU) round-trips.
    for d in [plant, heading] {
        assert_eq!(DesignFile::parse(&d.to_toml(), "normalised").unwrap(), d);
    }
}

#[test]
fn remus_design_file_errors_name_the_field() {
    let base = "kind = \"remus\"\n[remus]\nU = 1.5\n";
    assert!(DesignFile::parse(base, "ok.toml").is_ok());
    let e = DesignFile::parse(&base.replace("U = 1.5", "rate_limit = -1.0"), "r.toml").unwrap_err();
    assert_eq!(e.field, "remus");
    assert!(e.reason.contains("rate_limit"), "{e}");
    let e = DesignFile::parse("kind = \"remus\"\n", "r.toml").unwrap_err();
    assert_eq!(e.field, "[remus]");
    let with_plant = format!("{base}[plant]\nA = [[1.0]]\nB = [1.0]\n");
    let e = DesignFile::parse(&with_plant, "r.toml").unwrap_err();
    assert_eq!(e.field, "[plant]");
    let fsmc_with_remus = "kind = \"plant\"\n[plant]\nA = [[1.0]]\nB = [1.0]\n[remus]\n";
    let e = DesignFile::parse(fsmc_with_remus, "p.toml").unwrap_err();
    assert_eq!(e.field, "[remus]");
    let bad_limits = "kind = \"fsmc\"\n[plant]\nA = [[2.0, 0.0], [1.0, 0.0]]\nB = [1.0, 0.0]\n\
        [controller]\nC = [1.0, 1.0]\nu_min = 1.0\nu_max = -1.0\n";
    let e = DesignFile::parse(bad_limits, "f.toml").unwrap_err();
    assert_eq!(e.field, "controller.u_min");
}

#[test]
fn controller_limits_clamp_u_and_stop_integrating() {
    // A 90° heading change through the shipped design with the rudder limited to 5° in both
    // the plant and the controller: u never leaves ±5°, and leaves the limit again.
    let design = shipped("FSMC_Heading.toml")
        .as_fsmc()
        .unwrap()
        .controller_design()
        .unwrap();
    let limit = 5.0 * DEG;
    let mut ctrl = Fsmc::new(&design);
    ctrl.set_u_limits(-limit, limit).unwrap();
    let mut plant = SteeringPlant::new(SteeringParameters {
        rudder_limit: limit,
        ..SteeringParameters::DEFAULT
    })
    .unwrap();
    let x_ref = [0.0, 0.0, 90.0 * DEG];
    let h = 0.01;
    let (mut at_limit, mut max_u) = (0, 0.0_f64);
    for k in 0..4000 {
        let s = ctrl.step(&plant.state(), &x_ref, h);
        plant
            .advance(k as f64 * h, h, s.u)
            .expect("a step within WORK_BUDGET");
        max_u = max_u.max(ctrl.u().abs());
        if ctrl.u().abs() == limit {
            at_limit += 1;
        }
    }
    assert!(max_u <= limit, "{max_u}");
    assert!(
        at_limit > 10,
        "the manoeuvre reaches the limit ({at_limit} samples)"
    );
    assert!(ctrl.u().abs() < limit, "u left the limit");
    assert!((plant.state()[2] - 90.0 * DEG).abs() < 0.5 * DEG);
    assert!(ctrl.set_u_limits(1.0, 1.0).is_err());
    assert!(ctrl.set_u_limits(f64::NAN, 1.0).is_err());
}
