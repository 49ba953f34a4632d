//! Every controller on NMNPLV with the earthquake input: the table stays inside the
//! workspace (no end-stop contact, a finite run), the error ends bounded, and FL-RMNP's
//! quality index q_x (Hahn 25a) exceeds PD's.

mod control_common;

use control_common::ride_earthquake;
use servohex::control;

#[test]
fn every_controller_rides_the_earthquake_on_nmnplv() {
    let mut q = Vec::new();
    // Nanua's schemes belong to the hydraulic platform (tests/control_force.rs)
    for (name, _, _) in control::CONTROLLERS.iter().filter(|c| !control::HYDRAULIC_CONTROLLERS.contains(&c.0)) {
        q.push((*name, ride_earthquake(name)));
    }
    let qx = |n: &str| q.iter().find(|(m, _)| *m == n).unwrap().1;
    assert!(qx("FL-RMNP") > qx("PD"), "q_x: FL-RMNP {} vs PD {}", qx("FL-RMNP"), qx("PD"));
    // Hahn's classes in order of quality: PD < MS < CF < FL
    assert!(qx("PD") < qx("MS") && qx("MS") < qx("CF-RM") && qx("CF-RM") < qx("FL-RMNP"), "{q:?}");
}
