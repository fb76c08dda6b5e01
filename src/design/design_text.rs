//! The design file `fsmc design` writes: an ordinary `kind = "fsmc"` design file (the one
//! `fsmc export --design` reads), every number with a comment saying where it came from.

use super::{Designed, ModelSource};
use fsmc_control::numbers::readable;
use fsmc_control::synthesis::gains::{self, Choice};
use fsmc_control::synthesis::readable_list;
use std::fmt::Write as _;

/// A number as TOML: Rust's shortest round-trip form, always with a decimal point or
/// exponent (so that TOML reads a float).
fn number(x: f64) -> String {
    let text = format!("{x:?}");
    if text.contains(['.', 'e', 'E']) {
        text
    } else {
        format!("{text}.0")
    }
}

fn numbers<'a>(values: impl IntoIterator<Item = &'a f64>) -> String {
    let list: Vec<String> = values.into_iter().map(|v| number(*v)).collect();
    format!("[{}]", list.join(", "))
}

/// A list for people (comments): six significant digits.
fn readable_numbers(values: &[f64]) -> String {
    let list: Vec<String> = values.iter().map(|v| readable(*v)).collect();
    format!("[{}]", list.join(", "))
}

fn comment(out: &mut String, text: &str) {
    for line in text.lines() {
        let _ = writeln!(out, "# {line}");
    }
}

fn gain(out: &mut String, name: &str, choice: &Choice<f64>) {
    comment(out, &choice.reason);
    let _ = writeln!(out, "{name} = {}", number(choice.value));
}

/// The text of the design file for `designed`, with `model_identifier` (a valid C
/// identifier) and the command line that made it (as a comment).
pub fn design_toml(designed: &Designed, model_identifier: &str, command: &str) -> String {
    let s = &designed.synthesis;
    let t = &s.tuning;
    let ts = designed.spec.sample_period;
    let mut out = String::new();
    comment(
        &mut out,
        "FSMC design written by `fsmc design` (docs/design.md explains every rule below).",
    );
    comment(&mut out, &format!("Command: {command}"));
    let _ = writeln!(out, "kind = \"fsmc\"");
    let _ = writeln!(out, "model_identifier = \"{model_identifier}\"");
    let description = match &designed.source {
        ModelSource::Matrices => {
            "FSMC designed by fsmc design for a plant given as matrices".to_string()
        }
        ModelSource::Identified(id) => format!(
            "FSMC designed by fsmc design for {} (input {}, states {})",
            id.plant.replace('"', "'").replace('\\', "/"),
            id.input,
            id.states.join(", ")
        ),
    };
    let _ = writeln!(out, "description = \"{}\"", description.replace('"', "'"));
    let _ = writeln!(out);
    let _ = writeln!(out, "[plant]");
    match &designed.source {
        ModelSource::Matrices => comment(&mut out, "Given as matrices (--A, --B)."),
        ModelSource::Identified(id) => {
            let mut text = format!(
                "Identified through FMI from {}: least squares on x(k+1) = Phi x(k) + Gamma u(k) (+ Gamma_d d(k)) + c,\n\
                 white +-1 excitation held over steps of Ts_id = {} s from the operating point, then A, B from the\n\
                 real logarithm of [[Phi, Gamma, c], [0, I]] / Ts_id.\n\
                 Accepted amplitude {} (after {} amplitudes, {} fmi2DoStep calls): it agrees with the fit at 10x the\n\
                 amplitude to {} (the linearity test, accepted below {}); relative one-step residual {}\n\
                 (accepted below {}), scaled regressor condition number {}.",
                id.plant,
                readable(id.step),
                readable(id.amplitude),
                id.amplitudes_tried,
                id.steps,
                readable(id.difference),
                readable(fsmc_control::synthesis::identify::LTI_TOLERANCE),
                readable(id.residual),
                readable(fsmc_control::synthesis::identify::MAX_RESIDUAL),
                readable(id.condition),
            );
            let _ = write!(
                text,
                "\nOperating point: {} = {}, {} = {}",
                id.states.join(", "),
                readable_numbers(&id.x_op),
                id.input,
                readable(id.u_op)
            );
            if !id.parameters.is_empty() {
                let list: Vec<String> = id
                    .parameters
                    .iter()
                    .map(|(n, v)| format!("{n} = {}", readable(*v)))
                    .collect();
                let _ = write!(text, " (parameters {})", list.join(", "));
            }
            let _ = write!(
                text,
                "; drift there {} (0 at an equilibrium).\nThe controller acts on x - x_ref: set its inputs x_ref to the operating point (or the set point).",
                readable_numbers(&id.drift)
            );
            if let Some(d) = id.perturbation {
                let _ = write!(
                    text,
                    "\nCross-checked by re-initialising with perturbed start values (--state-start, central differences of one step): agrees to {d_text}.",
                    d_text = readable(d)
                );
            }
            if let (Some(name), Some((k, unmatched))) = (&id.disturbance, id.matching) {
                let _ = write!(
                    text,
                    "\nDisturbance input {name}: B_d = k B with k = {} (unmatched part {} of |B_d|).",
                    readable(k),
                    readable(unmatched)
                );
            }
            comment(&mut out, &text);
        }
    }
    comment(
        &mut out,
        &format!(
            "Open-loop eigenvalues: {}.",
            readable_list(&designed.eigenvalues)
        ),
    );
    let rows: Vec<String> = designed.a.row_iter().map(|r| numbers(r.iter())).collect();
    let _ = writeln!(out, "A = [{}]", rows.join(", "));
    let _ = writeln!(out, "B = {}", numbers(designed.b.iter()));
    let _ = writeln!(out);
    let _ = writeln!(out, "[controller]");
    comment(
        &mut out,
        &format!(
            "Sliding-mode zeros {} ({}).\n\
             C by Ackermann's formula for sliding surfaces, C = e_n' [B AB ... A^(n-1)B]^-1 p(A), p the polynomial of the\n\
             zeros, computed in the controller-Hessenberg basis; it gives CB = 1 > 0. The zeros of (A, B, C) recomputed:\n\
             {} (relative error {}).",
            readable_list(&s.surface.requested),
            s.zeros.reason,
            readable_list(&s.surface.achieved),
            readable(s.surface.placement_error)
        ),
    );
    let _ = writeln!(out, "C = {}", numbers(s.surface.c.iter()));
    gain(&mut out, "lambda", &t.lambda);
    gain(&mut out, "gamma", &t.gamma);
    comment(
        &mut out,
        &format!(
            "The sliding condition needs delta > |(CAB + lambda CB) d + CB d'| <= {} (CB = {}, CAB = {}).",
            readable(t.sliding_bound),
            readable(t.cb),
            readable(t.cab)
        ),
    );
    gain(&mut out, "delta", &t.delta);
    comment(
        &mut out,
        &format!(
            "Estimator bandwidth a = beta + |CB| rho/epsilon = {} rad/s: Ts*a = {} (the sampled estimator diverges at 2\n\
             and oscillates above 1: a margin of {}x on stability); a >= a_min = {} rad/s ({}x the declared\n\
             disturbance's R/D, {}x the loop's fastest rate).",
            readable(t.bandwidth),
            readable(t.bandwidth * ts),
            readable(2.0 / (t.bandwidth * ts)),
            readable(t.bandwidth_min),
            readable(gains::DISTURBANCE_SEPARATION),
            readable(gains::LOOP_SEPARATION)
        ),
    );
    gain(&mut out, "beta", &t.beta);
    gain(&mut out, "rho", &t.rho);
    gain(&mut out, "epsilon", &t.epsilon);
    gain(&mut out, "u0", &t.u0);
    comment(
        &mut out,
        "The controller samples every Ts, whatever communication step the host takes (--sample-period).",
    );
    let _ = writeln!(out, "sample_period = {}", number(ts));
    if let Some(lo) = designed.spec.u_min {
        comment(
            &mut out,
            "Actuator limits (--u-min, --u-max): u is clamped there and not integrated beyond them.",
        );
        let _ = writeln!(out, "u_min = {}", number(lo));
    }
    if let Some(hi) = designed.spec.u_max {
        let _ = writeln!(out, "u_max = {}", number(hi));
    }
    out
}
