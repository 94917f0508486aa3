//! Stress events (`src/mill/stress_events.rs`): a pair's bead-bead contacts count once until its
//! gap opens beyond the lubrication range.

use comminute::mill::stress_events::StressEvents;
use nalgebra::Vector3;

type V3 = Vector3<f64>;

#[test]
fn a_pair_counts_again_only_after_its_gap_opens_beyond_the_range() {
    // Two beads of 1 mm radius (mean radius 1 mm), range 0.05: the film ends at a gap of 50 um.
    let mut ev = StressEvents::new(0.05);
    let radius = [1e-3, 1e-3, 1e-3];
    // Slots hold ids 2, 0, 1 (the sort has moved the beads).
    let ids = [2u32, 0, 1];
    let at = |gap: f64| {
        [
            V3::new(0.0, 0.0, 0.0),
            V3::new(2e-3 + gap, 0.0, 0.0),
            V3::new(1.0, 0.0, 0.0),
        ]
    };
    assert!(ev.onset(2, 0, 1e-6), "first contact of the pair");
    // The beads rebound to a gap of 40 um and touch again: the same event.
    ev.release(&ids, &at(40e-6), &radius);
    assert_eq!(ev.pairs_in_film(), 1);
    assert!(!ev.onset(0, 2, 5e-7), "a re-contact inside the film");
    // They part to 60 um: the next contact is a new event.
    ev.release(&ids, &at(60e-6), &radius);
    assert_eq!(ev.pairs_in_film(), 0);
    assert!(ev.onset(2, 0, 2e-6));
    // Another pair is its own event.
    assert!(ev.onset(1, 2, 3e-6));
    assert_eq!(ev.events(), 3);
    assert_eq!(ev.first_onset_energy_j, vec![1e-6, 2e-6, 3e-6]);
    // A window's start forgets the film.
    ev.clear_film();
    assert!(ev.onset(0, 2, 1e-6));
}

#[test]
fn unequal_beads_leave_the_film_at_their_mean_radius() {
    // Radii 1 and 3 mm: mean radius 2 R* = 1.5 mm, so the film ends at 75 um.
    let mut ev = StressEvents::new(0.05);
    let radius = [1e-3, 3e-3];
    let ids = [0u32, 1];
    let at = |gap: f64| [V3::zeros(), V3::new(4e-3 + gap, 0.0, 0.0)];
    ev.onset(0, 1, 1e-6);
    ev.release(&ids, &at(70e-6), &radius);
    assert_eq!(ev.pairs_in_film(), 1);
    ev.release(&ids, &at(80e-6), &radius);
    assert_eq!(ev.pairs_in_film(), 0);
}

#[test]
fn the_default_mill_reports_fewer_events_than_collisions() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_comminute"))
        .arg("mill")
        .arg(root.join("data/scenes/default_mill.toml"))
        .args(["--duration", "0.06", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let (c, e) = (
        s["collisions_per_s"].as_f64().unwrap(),
        s["stress_events_per_s"].as_f64().unwrap(),
    );
    assert_eq!(s["stress_event_range_over_radius"].as_f64(), Some(0.05));
    // Beads of a dense bed touch several times per event (0.37 events per collision in the
    // default mill over its full measurement); every event begins with a collision.
    assert!(e > 0.0 && e < 0.8 * c, "events {e} /s, collisions {c} /s");
    assert!(s["stress_event_energy"]["mean_j"].as_f64().unwrap() > 0.0);
}
