//! The centre of mass, its Jacobian and bias, and the centroidal momentum matrix and
//! bias (`opspace::centroidal`): identities on random states of every identity model
//! (arms, trees, random trees with continuous, prismatic and spherical joints,
//! free-flyers, planar bases, pybullet's humanoid), a two-link robot derived by hand, and
//! the input checks.

mod common;

use common::*;
use opspace::nalgebra::{DMatrix, Matrix3, Vector3, Vector6};
use opspace::spatial::skew;
use opspace::*;

const SAMPLES: usize = 6;

fn for_each_state(mut f: impl FnMut(&str, &Model, &mut Data, &[f64], &[f64], &[f64])) {
    for (name, model) in identity_models() {
        let mut data = Data::new(&model);
        let mut r = rng(7);
        for _ in 0..SAMPLES {
            let q = model.random_configuration(&mut r);
            let v = random_vec(model.dof(), 2.0, &mut r);
            let a = random_vec(model.dof(), 2.0, &mut r);
            f(&name, &model, &mut data, &q, &v, &a);
        }
    }
}

/// The momentum `[p; L_c]` of the moving bodies summed body by body from their centre
/// of mass velocities and angular velocities (public accessors only), and the centre
/// of mass.
fn momentum_of_bodies(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
) -> (Vector6<f64>, Vector3<f64>) {
    forward_kinematics_velocity(model, data, q, v).unwrap();
    let (mut m, mut first) = (0.0, Vector3::zeros());
    for k in 0..model.dof() {
        let b = model.body_inertia(k);
        let c = data.body_position(k) + data.body_rotation(k) * b.com;
        m += b.mass;
        first += c * b.mass;
    }
    let com = first / m;
    let (mut p, mut l) = (Vector3::zeros(), Vector3::zeros());
    for k in 0..model.dof() {
        let b = model.body_inertia(k);
        let r = data.body_rotation(k);
        let c = data.body_position(k) + r * b.com;
        let tw = data.body_velocity(k);
        let vc = tw.linear_at(&c);
        p += vc * b.mass;
        l += (c - com).cross(&vc) * b.mass + r * b.inertia * r.transpose() * tw.w;
    }
    (Vector6::new(p.x, p.y, p.z, l.x, l.y, l.z), com)
}

fn scale_of(x: &[f64]) -> f64 {
    max_abs(x).max(1.0)
}

#[test]
fn com_jacobian_is_the_linear_rows_of_ag_over_the_mass() {
    for_each_state(|name, model, data, q, _, _| {
        let ag = centroidal_momentum_matrix(model, data, q).unwrap().clone();
        let jc = com_jacobian(model, data, q).unwrap().clone();
        let m = model.moving_mass();
        let top = ag.rows(0, 3).into_owned() / m;
        assert!(
            rel_to_size(jc.as_slice(), top.as_slice()) < 1e-14,
            "{name}: J_c ≠ A_g[0..3] / M"
        );
    });
}

#[test]
fn centre_of_mass_and_momentum_equal_the_sums_over_bodies() {
    for_each_state(|name, model, data, q, v, _| {
        let (h_ref, c_ref) = momentum_of_bodies(model, data, q, v);
        let c = center_of_mass(model, data, q).unwrap();
        assert!(
            (c - c_ref).norm() < 1e-12 * c_ref.norm().max(1.0),
            "{name}: c"
        );
        let ag = centroidal_momentum_matrix(model, data, q).unwrap().clone();
        let agv = &ag * opspace::nalgebra::DVector::from_column_slice(v);
        let h = centroidal_momentum(model, data, q, v).unwrap();
        let s = scale_of(h_ref.as_slice());
        assert!(
            max_abs_diff(agv.as_slice(), h_ref.as_slice()) < 1e-12 * s,
            "{name}: A_g v ≠ the bodies' momentum: {agv} vs {h_ref}"
        );
        assert!(
            max_abs_diff(h.as_slice(), h_ref.as_slice()) < 1e-12 * s,
            "{name}: h_g ≠ the bodies' momentum"
        );
    });
}

#[test]
fn com_jacobian_equals_finite_differences_of_the_centre_of_mass() {
    let dt = 1e-6;
    for_each_state(|name, model, data, q, v, _| {
        let jc = com_jacobian(model, data, q).unwrap().clone();
        let jv = &jc * opspace::nalgebra::DVector::from_column_slice(v);
        let cp = center_of_mass(model, data, &model.integrate(q, v, dt).unwrap()).unwrap();
        let cm = center_of_mass(model, data, &model.integrate(q, v, -dt).unwrap()).unwrap();
        let fd = (cp - cm) / (2.0 * dt);
        let err = (jv.fixed_rows::<3>(0) - fd).norm() / fd.norm().max(1.0);
        assert!(err < 1e-7, "{name}: J_c v vs finite differences: {err:.2e}");
    });
}

/// Along `q(t) = q₀ ⊕ (v₀ t + ½ a t²)`, `v(t) = v₀ + a t`: `d/dt (A_g v) = A_g a + Ȧ_g v`
/// and `c̈ = J_c a + J̇_c v` (central differences).
#[test]
fn rates_along_a_trajectory_equal_ag_a_plus_the_bias() {
    let dt = 1e-4;
    for_each_state(|name, model, data, q, v, a| {
        let n = model.dof();
        let at = |t: f64| -> (Vec<f64>, Vec<f64>) {
            let xi: Vec<f64> = (0..n).map(|i| v[i] * t + 0.5 * a[i] * t * t).collect();
            let vt: Vec<f64> = (0..n).map(|i| v[i] + a[i] * t).collect();
            (model.integrate(q, &xi, 1.0).unwrap(), vt)
        };
        let (qp, vp) = at(dt);
        let (qm, vm) = at(-dt);
        let hp = centroidal_momentum(model, data, &qp, &vp).unwrap();
        let hm = centroidal_momentum(model, data, &qm, &vm).unwrap();
        let cp = center_of_mass(model, data, &qp).unwrap();
        let cm = center_of_mass(model, data, &qm).unwrap();
        let c0 = center_of_mass(model, data, q).unwrap();
        let ag = centroidal_momentum_matrix(model, data, q).unwrap().clone();
        let jc = com_jacobian(model, data, q).unwrap().clone();
        let av = opspace::nalgebra::DVector::from_column_slice(a);
        let bias = centroidal_momentum_bias(model, data, q, v).unwrap();
        let cbias = com_bias_acceleration(model, data, q, v).unwrap();
        let dh = (hp - hm) / (2.0 * dt);
        let pred = &ag * &av + bias;
        let err = max_abs_diff(dh.as_slice(), pred.as_slice()) / scale_of(dh.as_slice());
        assert!(err < 1e-6, "{name}: dh_g/dt vs A_g a + bias: {err:.2e}");
        let ddc = (cp - 2.0 * c0 + cm) / (dt * dt);
        let predc = (&jc * &av).fixed_rows::<3>(0) + cbias;
        let err = (ddc - predc).norm() / ddc.norm().max(1.0);
        assert!(err < 1e-5, "{name}: c̈ vs J_c a + J̇_c v: {err:.2e}");
        // The bias alone: its top rows over the mass are J̇_c v.
        let m = model.moving_mass();
        assert!((bias.fixed_rows::<3>(0) / m - cbias).norm() < 1e-12 * cbias.norm().max(1.0));
    });
}

#[test]
fn from_kinematics_fills_the_same_buffers() {
    for_each_state(|name, model, data, q, v, _| {
        let c = center_of_mass(model, data, q).unwrap();
        let ag = centroidal_momentum_matrix(model, data, q).unwrap().clone();
        let jc = com_jacobian(model, data, q).unwrap().clone();
        let h = centroidal_momentum(model, data, q, v).unwrap();
        let b = centroidal_momentum_bias(model, data, q, v).unwrap();
        let cb = com_bias_acceleration(model, data, q, v).unwrap();
        let mut d2 = Data::new(model);
        forward_kinematics(model, &mut d2, q).unwrap();
        centroidal_from_kinematics(model, &mut d2, Some(v)).unwrap();
        let tol = 1e-13;
        assert!((d2.com() - c).norm() < tol * c.norm().max(1.0), "{name}");
        assert!(rel_to_size(d2.centroidal_momentum_matrix().as_slice(), ag.as_slice()) < tol);
        assert!(rel_to_size(d2.com_jacobian().as_slice(), jc.as_slice()) < tol);
        assert!(rel_to_size(d2.centroidal_momentum().as_slice(), h.as_slice()) < tol);
        assert!(rel_to_size(d2.centroidal_momentum_bias().as_slice(), b.as_slice()) < tol);
        assert!(rel_to_size(d2.com_bias_acceleration().as_slice(), cb.as_slice()) < tol);
        // Without v: c, J_c and A_g only.
        let mut d3 = Data::new(model);
        forward_kinematics(model, &mut d3, q).unwrap();
        centroidal_from_kinematics(model, &mut d3, None).unwrap();
        assert!(rel_to_size(d3.centroidal_momentum_matrix().as_slice(), ag.as_slice()) < tol);
        assert_eq!(d3.centroidal_momentum(), &Vector6::zeros());
    });
}

/// On a free-flyer (`v = [v; ω]` in the root's frame, rotation `R`, origin `p`): the
/// linear momentum of the root's translation is `M R`, of its rotation `−M [c − p]× R`;
/// translation makes no angular momentum about `c`; rotation makes `I_c R`, `I_c` the
/// composite rotational inertia about the centre of mass. Moving the root by `d` moves
/// `c` by `d` and changes neither `A_g` nor the bias.
#[test]
fn free_flyer_root_blocks_and_translation_invariance() {
    for (name, model) in [
        ("talos_floating_base", floating_base("talos")),
        ("panda_floating_base", floating_base("panda")),
        ("talos_floating", floating_talos()),
    ] {
        let mut data = Data::new(&model);
        let mut r = rng(3);
        let j = &model.joints()[0];
        assert_eq!(
            (j.kind, j.idx_q, j.idx_v),
            (JointKind::Floating, 0, 0),
            "{name}"
        );
        for _ in 0..SAMPLES {
            let q = model.random_configuration(&mut r);
            let v = random_vec(model.dof(), 2.0, &mut r);
            let m = model.moving_mass();
            let c = center_of_mass(&model, &mut data, &q).unwrap();
            let ag = centroidal_momentum_matrix(&model, &mut data, &q)
                .unwrap()
                .clone();
            let bias = centroidal_momentum_bias(&model, &mut data, &q, &v).unwrap();
            // The root body: the free-flyer's last axis body.
            let rot = *data.body_rotation(5);
            let p = *data.body_position(5);
            let mut ic = Matrix3::zeros();
            for k in 0..model.dof() {
                let b = model.body_inertia(k);
                let rk = data.body_rotation(k);
                let d = data.body_position(k) + rk * b.com - c;
                ic += rk * b.inertia * rk.transpose() + skew(&d).transpose() * skew(&d) * b.mass;
            }
            let block = |i: usize, j: usize| ag.fixed_view::<3, 3>(i, j).into_owned();
            let tol = 1e-12 * m.max(ic.abs().max());
            assert!((block(0, 0) - rot * m).abs().max() < tol, "{name}: M R");
            assert!(
                (block(0, 3) + skew(&(c - p)) * rot * m).abs().max() < tol,
                "{name}: −M [c − p]× R"
            );
            assert!(
                block(3, 0).abs().max() < tol,
                "{name}: no angular from translation"
            );
            assert!((block(3, 3) - ic * rot).abs().max() < tol, "{name}: I_c R");
            // Translation invariance.
            let d = Vector3::new(0.7, -1.3, 2.1);
            let mut q2 = q.clone();
            for i in 0..3 {
                q2[i] += d[i];
            }
            let c2 = center_of_mass(&model, &mut data, &q2).unwrap();
            assert!(
                (c2 - c - d).norm() < 1e-12 * (1.0 + c.norm() + d.norm()),
                "{name}: c"
            );
            let ag2 = centroidal_momentum_matrix(&model, &mut data, &q2).unwrap();
            assert!(
                rel_to_size(ag2.as_slice(), ag.as_slice()) < 1e-12,
                "{name}: A_g"
            );
            let bias2 = centroidal_momentum_bias(&model, &mut data, &q2, &v).unwrap();
            assert!(
                rel_to_size(bias2.as_slice(), bias.as_slice()) < 1e-12,
                "{name}: bias"
            );
        }
    }
}

/// A planar two-link arm in the `xy` plane at height `z₀` on a fixed base of its own
/// mass (left out): link `i` of mass `mᵢ`, centre of mass `lᵢc` along it, inertia
/// `Izzᵢ` about it; `c₁ = l₁c(cos θ₁, sin θ₁)`, `c₂ = l₁(cos θ₁, sin θ₁) + l₂c(cos θ₁₂,
/// sin θ₁₂)`, everything derived by hand.
#[test]
fn two_link_arm_by_hand() {
    let (m1, m2, l1, l1c, l2c, i1, i2, z0) = (2.0, 1.5, 0.6, 0.25, 0.3, 0.04, 0.03, 0.4);
    let urdf = format!(
        r#"<robot name="two"><link name="base"><inertial><mass value="5"/>
          <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
        <link name="l1"><inertial><origin xyz="{l1c} 0 0"/><mass value="{m1}"/>
          <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="{i1}"/></inertial></link>
        <link name="l2"><inertial><origin xyz="{l2c} 0 0"/><mass value="{m2}"/>
          <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.015" iyz="0" izz="{i2}"/></inertial></link>
        <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
          <origin xyz="0 0 {z0}"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
        <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
          <origin xyz="{l1} 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
        </robot>"#
    );
    let model = Model::from_urdf_str(&urdf).unwrap();
    let mut data = Data::new(&model);
    let m = m1 + m2;
    assert_eq!(model.moving_mass(), m);
    for (t1, t2, w1, w2) in [
        (0.3, -0.7, 1.1, -0.4),
        (-2.0, 1.2, 0.5, 2.0),
        (0.0, 0.0, 1.0, 1.0),
    ] {
        let (s1, c1) = f64::sin_cos(t1);
        let (s12, c12) = f64::sin_cos(t1 + t2);
        let p1 = Vector3::new(l1c * c1, l1c * s1, z0);
        let p2 = Vector3::new(l1 * c1 + l2c * c12, l1 * s1 + l2c * s12, z0);
        let com = (p1 * m1 + p2 * m2) / m;
        // ∂cᵢ/∂θⱼ.
        let d11 = Vector3::new(-l1c * s1, l1c * c1, 0.0);
        let d21 = Vector3::new(-l1 * s1 - l2c * s12, l1 * c1 + l2c * c12, 0.0);
        let d22 = Vector3::new(-l2c * s12, l2c * c12, 0.0);
        let lin1 = d11 * m1 + d21 * m2;
        let lin2 = d22 * m2;
        let ang1 = ((p1 - com).cross(&d11) * m1 + (p2 - com).cross(&d21) * m2).z + i1 + i2;
        let ang2 = ((p2 - com).cross(&d22) * m2).z + i2;
        let ag_ref = DMatrix::from_row_slice(
            6,
            2,
            &[
                lin1.x, lin2.x, lin1.y, lin2.y, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, ang1, ang2,
            ],
        );
        // c̈ᵢ at θ̈ = 0.
        let w12 = w1 + w2;
        let a1 = -Vector3::new(c1, s1, 0.0) * (l1c * w1 * w1);
        let a2 = -Vector3::new(c1, s1, 0.0) * (l1 * w1 * w1)
            - Vector3::new(c12, s12, 0.0) * (l2c * w12 * w12);
        let acom = (a1 * m1 + a2 * m2) / m;
        let dl = ((p1 - com).cross(&a1) * m1 + (p2 - com).cross(&a2) * m2).z;
        let q = [t1, t2];
        let v = [w1, w2];
        let c = center_of_mass(&model, &mut data, &q).unwrap();
        assert!((c - com).norm() < 1e-14, "c {c} vs {com}");
        let ag = centroidal_momentum_matrix(&model, &mut data, &q).unwrap();
        assert!((ag - &ag_ref).abs().max() < 1e-14, "A_g {ag} vs {ag_ref}");
        let jc = com_jacobian(&model, &mut data, &q).unwrap();
        assert!((jc - ag_ref.rows(0, 3) / m).abs().max() < 1e-14, "J_c");
        let h = centroidal_momentum(&model, &mut data, &q, &v).unwrap();
        let h_ref = &ag_ref * opspace::nalgebra::DVector::from_column_slice(&v);
        assert!(max_abs_diff(h.as_slice(), h_ref.as_slice()) < 1e-14, "h_g");
        let cb = com_bias_acceleration(&model, &mut data, &q, &v).unwrap();
        assert!((cb - acom).norm() < 1e-13, "J̇_c v {cb} vs {acom}");
        let b = centroidal_momentum_bias(&model, &mut data, &q, &v).unwrap();
        let b_ref = Vector6::new(acom.x * m, acom.y * m, 0.0, 0.0, 0.0, dl);
        assert!((b - b_ref).abs().max() < 1e-13, "Ȧ_g v {b} vs {b_ref}");
    }
}

#[test]
fn inputs_are_checked() {
    let model = robot("panda");
    let other = robot("ur5");
    let mut data = Data::new(&model);
    let q = model.neutral();
    let v = vec![0.1; model.dof()];
    let dim = |e: Error, arg: &str| {
        assert!(
            matches!(&e, Error::Dimension { argument, .. } if *argument == arg),
            "{e:?}"
        )
    };
    dim(center_of_mass(&model, &mut data, &q[1..]).unwrap_err(), "q");
    dim(com_jacobian(&model, &mut data, &[0.0; 3]).unwrap_err(), "q");
    dim(
        centroidal_momentum_matrix(&model, &mut data, &[]).unwrap_err(),
        "q",
    );
    dim(
        centroidal_momentum(&model, &mut data, &q, &v[1..]).unwrap_err(),
        "v",
    );
    dim(
        centroidal_momentum_bias(&model, &mut data, &q, &[0.0; 9]).unwrap_err(),
        "v",
    );
    dim(
        com_bias_acceleration(&model, &mut data, &q, &v[2..]).unwrap_err(),
        "v",
    );
    dim(
        centroidal_from_kinematics(&model, &mut data, Some(&v[1..])).unwrap_err(),
        "v",
    );
    let mut bad = v.clone();
    bad[3] = f64::NAN;
    let nonfinite = |e: Error, arg: &str, at: usize| {
        assert!(
            matches!(&e, Error::NonFinite { argument, index } if *argument == arg && *index == at),
            "{e:?}"
        )
    };
    nonfinite(
        centroidal_momentum(&model, &mut data, &q, &bad).unwrap_err(),
        "v",
        3,
    );
    nonfinite(
        centroidal_momentum_bias(&model, &mut data, &q, &bad).unwrap_err(),
        "v",
        3,
    );
    nonfinite(
        com_bias_acceleration(&model, &mut data, &q, &bad).unwrap_err(),
        "v",
        3,
    );
    nonfinite(
        centroidal_from_kinematics(&model, &mut data, Some(&bad)).unwrap_err(),
        "v",
        3,
    );
    let mut qbad = q.clone();
    qbad[1] = f64::INFINITY;
    nonfinite(
        center_of_mass(&model, &mut data, &qbad).unwrap_err(),
        "q",
        1,
    );
    nonfinite(
        centroidal_momentum_matrix(&model, &mut data, &qbad).unwrap_err(),
        "q",
        1,
    );
    // A Data of another model.
    let mut od = Data::new(&other);
    for e in [
        center_of_mass(&model, &mut od, &q).unwrap_err(),
        com_jacobian(&model, &mut od, &q).unwrap_err(),
        centroidal_from_kinematics(&model, &mut od, None).unwrap_err(),
    ] {
        assert!(matches!(e, Error::InvalidState { .. }), "{e:?}");
    }
    // No moving mass: the centre of mass is undefined.
    let massless = ModelBuilder::new("massless")
        .link("base", None)
        .link("l1", None)
        .joint(JointSpec::revolute("j1", "base", "l1").limits(Limits::position(-1.0, 1.0)))
        .build()
        .unwrap();
    {
        let mut md = Data::new(&massless);
        let e = center_of_mass(&massless, &mut md, &[0.0]).unwrap_err();
        assert!(matches!(e, Error::Assumption { .. }), "{e:?}");
        let e = centroidal_from_kinematics(&massless, &mut md, None).unwrap_err();
        assert!(matches!(e, Error::Assumption { .. }), "{e:?}");
    }
}

/// The identities above run on continuous (`(cos θ, sin θ)` in `q`), planar, floating
/// and spherical joints.
#[test]
fn the_models_include_continuous_planar_and_spherical_joints() {
    let models = identity_models();
    let has = |k: JointKind| {
        models
            .iter()
            .any(|(_, m)| m.joints().iter().any(|j| j.kind == k))
    };
    assert!(has(JointKind::Continuous) && has(JointKind::Planar) && has(JointKind::Floating));
    assert!(has(JointKind::Spherical));
}
