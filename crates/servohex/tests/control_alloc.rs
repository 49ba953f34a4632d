//! No controller allocates on the heap in its step: a counting global allocator watches
//! 100 steps of each at a moving state. It counts the test's own thread only: the harness's
//! threads allocate when they like (output capture, the slow-test timer on a loaded machine).

use nalgebra::Vector6;
use servohex::actuator::HydraulicValveKind;
use servohex::control;
use servohex::kinematics::LegVector;
use servohex::plant::{self, Measurements};
use servohex::signals::{Circle, CircleParams, Signal};
use servohex::{Config, Platform};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn controller_steps_do_not_allocate() {
    for info in control::CONTROLLERS {
        let name = info.name;
        // Nanua's schemes are designed for the hydraulic platform
        let (preset, plant_name) = if info.medium() == servohex::plant::Medium::Hydraulic { ("nanua-hydraulic", "NMHY") } else { ("hahn-map", "NMNPLV") };
        let cfg = Config::preset(preset).unwrap();
        let platform = Platform::new(&cfg).unwrap();
        let p = plant::build(&cfg, plant_name, HydraulicValveKind::Proportional).unwrap();
        let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
        let circle = Circle::new(home, CircleParams { turns: 1.0, ..Default::default() }).unwrap();
        let refs: Vec<_> = (0..100).map(|k| circle.sample(1.0 + 0.01 * k as f64)).collect();
        let mut x = p.equilibrium(&refs[0].pose).unwrap();
        for k in 0..6 {
            x[6 + k] = 0.5 * refs[0].velocity[k] + 0.01;
        }
        let m = Measurements::ideal(&p.outputs(&x, &LegVector::zeros()).unwrap());
        let mut c = control::build(&cfg, &platform, name).unwrap();
        let mut u = LegVector::zeros();
        let before = ALLOCATIONS.with(Cell::get);
        for (k, r) in refs.iter().enumerate() {
            c.step(1.0 + 0.01 * k as f64, &m, r, &mut u).unwrap();
        }
        let n = ALLOCATIONS.with(Cell::get) - before;
        assert_eq!(n, 0, "{name} allocated {n} times in 100 steps");
    }
}
