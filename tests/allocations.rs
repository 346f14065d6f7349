//! The hot paths allocate nothing once `Data` exists: a counting global allocator
//! watches every algorithm call.
#![allow(unsafe_code)] // a counting global allocator is unsafe by nature

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use common::*;
use opspace::nalgebra::DMatrix;
use opspace::*;

struct Counting;

thread_local! {
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        COUNT.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        COUNT.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations(f: impl FnOnce()) -> usize {
    let before = COUNT.with(|c| c.get());
    f();
    COUNT.with(|c| c.get()) - before
}

#[test]
fn algorithms_allocate_nothing_after_setup() {
    for name in ["panda", "talos"] {
        let model = fixture_model(name);
        let mut data = Data::new(&model);
        let n = model.dof();
        let mut r = rng(1);
        let q = random_q(&model, &mut r);
        let v = random_vec(n, 1.0, &mut r);
        let a = random_vec(n, 1.0, &mut r);
        let mut x = random_vec(n, 1.0, &mut r);
        let point = model
            .op_point(
                model.frames().last().unwrap().name.as_str(),
                [0.1, 0.0, 0.0],
            )
            .unwrap();
        let mut j = DMatrix::zeros(6, n);
        let count = allocations(|| {
            forward_kinematics(&model, &mut data, &q).unwrap();
            update_frame_placements(&model, &mut data);
            let _ = frame_pose(&model, &data, point.frame);
            frame_jacobian(
                &model,
                &mut data,
                &q,
                &point,
                ReferenceFrame::LocalWorldAligned,
                &mut j,
            )
            .unwrap();
            frame_jacobian(&model, &mut data, &q, &point, ReferenceFrame::Local, &mut j).unwrap();
            get_frame_jacobian(&model, &data, &point, ReferenceFrame::World, &mut j).unwrap();
            frame_bias_acceleration(&model, &mut data, &q, &v, &point).unwrap();
            crba(&model, &mut data, &q).unwrap();
            factorize(&model, &mut data).unwrap();
            solve_in_place(&model, &data, &mut x).unwrap();
            rnea(&model, &mut data, &q, &v, &a).unwrap();
            bias_forces(&model, &mut data, &q, &v).unwrap();
            gravity_forces(&model, &mut data, &q).unwrap();
            nonlinear_effects(&model, &mut data, &q, &v).unwrap();
            aba(&model, &mut data, &q, &v, &a).unwrap();
            kinetic_energy(&model, &mut data, &q, &v).unwrap();
            potential_energy(&model, &mut data, &q).unwrap();
        });
        assert_eq!(count, 0, "{name}: {count} allocations in the hot path");
        // The counter itself works.
        assert!(allocations(|| drop(vec![1u8; 16])) > 0);
    }
}
