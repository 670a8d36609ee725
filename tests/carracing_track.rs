//! CarRacing's track (`hirl::env::car_racing::track`) against Gymnasium
//! 1.4.0: for seeds 0..=19, three whose first attempts fail (36, 313, 2234:
//! 2, 3 and 4 attempts) and three above 2^32, every centre-line point and
//! road polygon (vertices and colour) is bit-identical to what
//! `env.reset(seed=s)` builds (`tests/python/carracing_tracks.py`), with the
//! same number of tiles and of `_create_track` attempts. Plus Python-free
//! checks of the track's shape and of how it uses the random stream.
//!
//! The Python half is listed as ignored without the venv, and skips
//! (one line) when its `gymnasium` / `Box2D` packages are missing, unless
//! `HIRL_REQUIRE_SETUP=1`.

mod carracing_common;
#[path = "python/mod.rs"]
mod python;

use carracing_common::hex_value;

use hirl::env::car_racing::track::{PolyKind, Track};
use hirl::env::Pcg64;
use serde_json::Value;
use std::path::Path;

/// Seeds compared with Gymnasium: 0..=19 (all succeed at once), three that
/// retry `_create_track` (continuing the stream), then three that need two
/// 32-bit words of `SeedSequence` entropy.
fn seeds() -> Vec<u64> {
    let mut s: Vec<u64> = (0..=19).collect();
    s.extend([36, 313, 2234]);
    s.extend([(1 << 32) + 5, 123_456_789_012, u64::MAX]);
    s
}

/// `float.hex()` text to `f64` bits.
fn hex_bits(v: &Value) -> u64 {
    hex_value(v).to_bits()
}

fn bits_of(vals: &Value) -> Vec<u64> {
    vals.as_array()
        .expect("array")
        .iter()
        .map(hex_bits)
        .collect()
}

#[test]
fn float_hex_reads_pythons_text() {
    for (s, v) in [
        ("0x0.0p+0", 0.0),
        ("-0x0.0p+0", -0.0),
        ("0x1.0000000000000p+0", 1.0),
        ("-0x1.8000000000000p+1", -3.0),
        ("0x1.999999999999ap-4", 0.1),
        ("0x1.fe00000000000p+7", 255.0),
        ("inf", f64::INFINITY),
    ] {
        assert_eq!(carracing_common::float_hex(s).to_bits(), v.to_bits(), "{s}");
    }
}

#[cfg_attr(not(hirl_python), ignore = "needs scripts/setup-python-envs.sh")]
#[test]
fn tracks_match_gymnasium_bit_for_bit() {
    if !python::need_modules("carracing_track", &["gymnasium", "Box2D"]) {
        return;
    }
    let seeds = seeds();
    let args: Vec<String> = seeds.iter().map(u64::to_string).collect();
    let args: Vec<&Path> = args.iter().map(Path::new).collect();
    let out = python::run_checker("carracing_tracks.py", &args);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), seeds.len(), "one line per seed:\n{out}");
    let mut summary = Vec::new();
    for (&seed, line) in seeds.iter().zip(lines) {
        let py: Value = serde_json::from_str(line).expect("json");
        assert_eq!(py["seed"].as_u64(), Some(seed));
        let track = Track::generate(&mut Pcg64::from_seed(seed));
        assert_eq!(
            Some(track.attempts as u64),
            py["attempts"].as_u64(),
            "seed {seed}: attempts"
        );
        assert_eq!(
            Some(track.tiles() as u64),
            py["tiles"].as_u64(),
            "seed {seed}: tiles"
        );

        let points = py["points"].as_array().expect("points");
        assert_eq!(points.len(), track.points.len(), "seed {seed}: points");
        for (i, (p, q)) in track.points.iter().zip(points).enumerate() {
            let ours = [p.alpha, p.beta, p.x, p.y].map(f64::to_bits);
            assert_eq!(
                ours.to_vec(),
                bits_of(q),
                "seed {seed}: point {i} {p:?} vs {q}"
            );
        }

        let polys = py["polys"].as_array().expect("polys");
        assert_eq!(polys.len(), track.polys.len(), "seed {seed}: polygons");
        let mut tile = 0;
        for (k, (p, q)) in track.polys.iter().zip(polys).enumerate() {
            let verts = q[0].as_array().expect("vertices");
            assert_eq!(verts.len(), 4, "seed {seed}: polygon {k}");
            for (v, w) in p.vertices.iter().zip(verts) {
                assert_eq!(
                    v.map(f64::to_bits).to_vec(),
                    bits_of(w),
                    "seed {seed}: polygon {k} {p:?} vs {q}"
                );
            }
            assert_eq!(
                p.color.map(f64::to_bits).to_vec(),
                bits_of(&q[1]),
                "seed {seed}: polygon {k} colour"
            );
            if let PolyKind::Tile { idx } = p.kind {
                assert_eq!(idx, tile, "seed {seed}: tiles in order");
                tile += 1;
            }
        }
        assert_eq!(
            tile,
            track.tiles(),
            "seed {seed}: one tile polygon per point"
        );
        summary.push(format!(
            "{seed}: {} tiles, {} attempt(s)",
            track.tiles(),
            track.attempts
        ));
    }
    eprintln!("bit-identical to Gymnasium: {}", summary.join("; "));
}

#[test]
fn track_is_a_closed_deterministic_lap() {
    let mut rng = Pcg64::from_seed(0);
    let track = Track::generate(&mut rng);
    assert_eq!(
        track,
        Track::generate(&mut Pcg64::from_seed(0)),
        "deterministic"
    );
    assert!(
        (100..=500).contains(&track.tiles()),
        "{} tiles",
        track.tiles()
    );

    let (first, last) = (&track.points[0], &track.points[track.tiles() - 1]);
    let gap = (first.x - last.x).hypot(first.y - last.y);
    assert!(gap < 2.0 * 21.0 / 6.0, "ends {gap} apart");
    for w in track.points.windows(2) {
        let step = (w[1].x - w[0].x).hypot(w[1].y - w[0].y);
        assert!((step - 21.0 / 6.0).abs() < 1e-9, "step {step}");
    }
    for p in &track.polys {
        assert!(p
            .vertices
            .iter()
            .flatten()
            .all(|v| v.is_finite() && v.abs() < 2000.0 / 6.0));
    }
    let borders = track
        .polys
        .iter()
        .filter(|p| p.kind == PolyKind::Border)
        .count();
    assert_eq!(track.polys.len(), track.tiles() + borders);

    // `generate` consumes the stream: the next track from it is another one.
    let next = Track::generate(&mut rng);
    assert_ne!(next.points, track.points);
}
