//! Times each stage of the forward pipeline separately (for performance work).

mod common;

use std::hint::black_box;

use sim_core::contact::contact_stage;
use sim_core::control::ControlOutput;
use sim_core::dynamics::dynamics_stage;
use sim_core::geometry::ConvexShape;
use sim_core::kinematics::finger_kinematics;
use sim_core::math::Vec2;
use sim_core::pipeline::{Data, joint_sensors};

/// Prints the mean time of one call of `f` over `n` calls.
fn time(label: &str, n: u32, mut f: impl FnMut()) {
    let ((), secs) = common::timed(|| (0..n).for_each(|_| f()));
    let ns = secs * 1e9 / f64::from(n);
    common::report(format_args!("{label:<28} {ns:7.1} ns"));
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (model, state, controller) = common::moving_grasp()?;
    let mut data = Data::default();
    let n = 2_000_000;
    let (x, xd) = (state.x, state.xdot);
    time("kinematics (both fingers)", n, || {
        for i in 0..2 {
            let off = 3 * i;
            finger_kinematics(
                &model.fingers()[i],
                black_box(&x[off..off + 3]),
                &xd[off..off + 3],
                &mut data.fingers[i],
            );
        }
    });
    time("contact (both)", n, || {
        contact_stage(
            &model,
            black_box(&x),
            &xd,
            &data.fingers,
            &state.anchors,
            &mut data.hints,
            &mut data.contact,
        );
    });
    let q = Vec2::new(0.011, 0.004);
    time("closest_point (one)", n, || {
        black_box(model.shape().closest_point(black_box(q), None));
    });
    let cp = model.shape().closest_point(q, None);
    time("arc_length (one)", n, || {
        black_box(model.shape().arc_length(black_box(cp.param)));
    });
    time("atan2 (one)", n, || {
        black_box(libm::atan2(black_box(0.3), black_box(-0.8)));
    });
    time("wrap_angle (one)", n, || {
        black_box(sim_core::math::wrap_angle(black_box(2.3)));
    });
    time("sin_cos (one)", n, || {
        black_box(sim_core::math::sin_cos(black_box(2.3)));
    });
    let mut out = ControlOutput::default();
    time("control", n, || {
        controller.torques(&joint_sensors(&model, 0.0, black_box(&xd), &data), &mut out);
    });
    time("dynamics", n, || {
        let ok = dynamics_stage(
            &model,
            &data.fingers,
            black_box(&data.contact),
            &out.torques,
            &mut data.dynamics,
        );
        black_box(ok.is_ok());
    });

    Ok(())
}
