//! A fuzz-style test in stable Rust: the bundled URDFs mutated at random — numbers
//! replaced by extreme or invalid ones, attributes and lines deleted or duplicated,
//! elements nested deeply, names swapped, joint types changed, texts truncated — and
//! loaded. Asserted for every mutant: loading never panics nor takes long, and every
//! model that loads gives finite `A`, `g` and `J` at its mid-range configuration.
//!
//! Bounded to about 20 s here; a longer run for developers:
//! `OPSPACE_FUZZ_SECONDS=600 cargo test --release --test fuzz_urdf -- --nocapture`.

mod common;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

use common::*;
use opspace::nalgebra::DMatrix;
use opspace::*;

const SEEDS: &[&str] = &[
    "spatial_9dof",
    "cartesian_macro_mini",
    "panda",
    "ur5",
    "kinova",
    "tiago_no_hand",
    "icub_reduced",
];

const NUMBERS: [&str; 14] = [
    "1e308", "-1e308", "1e-308", "0", "-1", "nan", "inf", "-inf", "1e20", "-1e9", "3.5", "", "abc",
    "1e400",
];

const TYPES: [&str; 8] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
    "bogus",
];

/// Byte ranges of the numbers in `t` (a digit or sign through the next quote or space).
fn number_spans(t: &str) -> Vec<(usize, usize)> {
    let b = t.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit());
        if starts && i > 0 && matches!(b[i - 1], b'"' | b' ' | b'\'') {
            let mut j = i + 1;
            while j < b.len()
                && (b[j].is_ascii_alphanumeric() || matches!(b[j], b'.' | b'-' | b'+'))
            {
                j += 1;
            }
            spans.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    spans
}

fn pick<'a>(r: &mut SmallRng, xs: &'a [&'a str]) -> &'a str {
    xs[r.random_range(0..xs.len())]
}

/// One random mutation of `t`.
fn mutate(t: &str, r: &mut SmallRng) -> String {
    let lines: Vec<&str> = t.lines().collect();
    if lines.is_empty() || !t.contains('>') {
        return t.to_string();
    }
    match r.random_range(0..8) {
        0 | 1 => {
            let spans = number_spans(t);
            if spans.is_empty() {
                return t.to_string();
            }
            let (a, b) = spans[r.random_range(0..spans.len())];
            format!("{}{}{}", &t[..a], pick(r, &NUMBERS), &t[b..])
        }
        2 => {
            // Delete an attribute.
            let eq: Vec<usize> = t.match_indices("=\"").map(|(i, _)| i).collect();
            if eq.is_empty() {
                return t.to_string();
            }
            let i = eq[r.random_range(0..eq.len())];
            let start = t[..i].rfind(' ').unwrap_or(i);
            let end = t[i + 2..].find('"').map(|e| i + 3 + e).unwrap_or(t.len());
            format!("{}{}", &t[..start], &t[end..])
        }
        3 => {
            // Delete or duplicate a line.
            let k = r.random_range(0..lines.len());
            let mut out: Vec<&str> = lines.clone();
            if r.random_bool(0.5) {
                out.remove(k);
            } else {
                out.insert(k, lines[k]);
            }
            out.join("\n")
        }
        4 => {
            // Nest deeply after a random tag.
            let tags: Vec<usize> = t.match_indices('>').map(|(i, _)| i + 1).collect();
            let at = tags[r.random_range(0..tags.len())];
            let k = [5usize, 60, 70, 500, 20_000][r.random_range(0..5)];
            let close = if r.random_bool(0.5) {
                "</x>".repeat(k)
            } else {
                String::new()
            };
            format!("{}{}{}{}", &t[..at], "<x>".repeat(k), close, &t[at..])
        }
        5 => {
            // Point a joint's parent or child at another link.
            let names: Vec<&str> = t
                .match_indices("<link name=\"")
                .filter_map(|(i, m)| t[i + m.len()..].split('"').next())
                .collect();
            let refs: Vec<usize> = t
                .match_indices("link=\"")
                .map(|(i, m)| i + m.len())
                .collect();
            if names.is_empty() || refs.is_empty() {
                return t.to_string();
            }
            let at = refs[r.random_range(0..refs.len())];
            let end = at + t[at..].find('"').unwrap_or(0);
            format!("{}{}{}", &t[..at], pick(r, &names), &t[end..])
        }
        6 => {
            let refs: Vec<usize> = t
                .match_indices("type=\"")
                .map(|(i, m)| i + m.len())
                .collect();
            if refs.is_empty() {
                return t.to_string();
            }
            let at = refs[r.random_range(0..refs.len())];
            let end = at + t[at..].find('"').unwrap_or(0);
            format!("{}{}{}", &t[..at], pick(r, &TYPES), &t[end..])
        }
        _ => {
            let mut cut = r.random_range(0..t.len());
            while !t.is_char_boundary(cut) {
                cut -= 1;
            }
            t[..cut].to_string()
        }
    }
}

/// Loads `text`; when a model loads, computes `A`, `g` and the last frame's `J` at the
/// mid-range configuration and says which is not finite, if any.
fn load_and_check(text: &str) -> std::result::Result<bool, String> {
    let Ok(model) = Model::from_urdf_str(text) else {
        return Ok(false);
    };
    if model.dof() > 200 {
        return Ok(true);
    }
    let mut data = Data::new(&model);
    let q = model.mid_range();
    let a = crba(&model, &mut data, &q).map_err(|e| format!("crba: {e}"))?;
    if a.iter().any(|x| !x.is_finite()) {
        return Err("A is not finite".into());
    }
    let g = gravity_forces(&model, &mut data, &q).map_err(|e| format!("gravity: {e}"))?;
    if g.iter().any(|x| !x.is_finite()) {
        return Err("g is not finite".into());
    }
    let frame = model.frames().len() - 1;
    let mut j = DMatrix::zeros(6, model.dof());
    frame_jacobian(
        &model,
        &mut data,
        &q,
        &OpPoint::frame_origin(frame),
        ReferenceFrame::LocalWorldAligned,
        &mut j,
    )
    .map_err(|e| format!("jacobian: {e}"))?;
    if j.iter().any(|x| !x.is_finite()) {
        return Err("J is not finite".into());
    }
    Ok(true)
}

#[test]
fn mutated_urdfs_never_panic_and_what_loads_is_finite() {
    let seconds: f64 = std::env::var("OPSPACE_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20.0);
    let texts: Vec<String> = SEEDS.iter().map(|n| robot_text(n)).collect();
    let mut r = rng(2026);
    let t0 = Instant::now();
    let (mut tried, mut loaded) = (0usize, 0usize);
    let mut failures: Vec<String> = Vec::new();
    while t0.elapsed() < Duration::from_secs_f64(seconds) && failures.len() < 5 {
        let seed = r.random_range(0..texts.len());
        let mut text = texts[seed].clone();
        for _ in 0..r.random_range(1..4) {
            text = mutate(&text, &mut r);
        }
        let started = Instant::now();
        // Panics are caught and counted (their messages silenced while loading).
        let hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let outcome = catch_unwind(AssertUnwindSafe(|| load_and_check(&text)));
        std::panic::set_hook(hook);
        let took = started.elapsed();
        tried += 1;
        match outcome {
            Ok(Ok(true)) => loaded += 1,
            Ok(Ok(false)) => {}
            Ok(Err(what)) => failures.push(format!("{}: {what}", SEEDS[seed])),
            Err(_) => failures.push(format!("{}: panicked", SEEDS[seed])),
        }
        if took > Duration::from_secs(2) {
            failures.push(format!("{}: took {took:?}", SEEDS[seed]));
        }
        if let Some(f) = failures.last() {
            if failures.len() == 1 && !f.is_empty() {
                let path = std::env::temp_dir().join("opspace-fuzz-failure.urdf");
                std::fs::write(&path, &text).ok();
            }
        }
    }
    println!(
        "{tried} mutants in {:.1} s, {loaded} loaded",
        t0.elapsed().as_secs_f64()
    );
    assert!(tried > 100, "only {tried} mutants");
    assert!(
        failures.is_empty(),
        "{failures:?} (the first failing text is in the temp dir: opspace-fuzz-failure.urdf)"
    );
}
