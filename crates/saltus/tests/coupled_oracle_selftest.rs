//! Self-tests of the coupled model's oracles (`support::coupled_oracle`): each oracle against
//! closed forms of special cases, against a second oracle, or against a crude RK4.

use crate::support::builders::{group, harm, params};
use crate::support::coupled_oracle::{
    Cx, all_contact_steady, complex_det, empty_structure_mode, energy, fixed_mode_rhs,
    occupied_modes, power, quadratic_eigenvalues, rk4_fixed_mode,
};
use saltus::models::jumper_structure::{CoupledParams, Group};
use std::f64::consts::PI;

/// `|a - b| / max(1, |b|)`.
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

fn assert_close(what: &str, a: f64, b: f64, tol: f64) {
    assert!(
        rel(a, b) <= tol,
        "{what}: {a} vs {b} (rel {:.3e} > {tol:e})",
        rel(a, b)
    );
}

/// The steady response `X cos(nu tau + alpha - delta)` of `x'' + 2 g r x' + r^2 x =
/// F cos(nu tau + alpha)`, as `(x, x')`, from the textbook amplitude and phase lag.
fn one_dof(r: f64, g: f64, force: f64, nu: f64, alpha: f64, tau: f64) -> (f64, f64) {
    let amp = force / ((r * r - nu * nu).powi(2) + (2.0 * g * r * nu).powi(2)).sqrt();
    let lag = (2.0 * g * r * nu).atan2(r * r - nu * nu);
    let arg = nu * tau + alpha - lag;
    (amp * arg.cos(), -nu * amp * arg.sin())
}

/// (a) mu = 0: the structure is not loaded by the person; its steady amplitude is
/// `P / sqrt((beta^2 - Omega^2)^2 + (2 zeta beta Omega)^2)`, and the person's `z` is the classic
/// 1-DOF response to the base acceleration `-phi w''` plus the actuator `-a(tau)`.
#[test]
fn coupled_oracle_mu_zero_is_structure_plus_base_excited_person() {
    let (omega, beta, zeta) = (0.9, 1.7, 0.03);
    let (r, gamma, phi) = (1.3, 0.2, 0.8);
    let (pa, chi) = (0.4, 0.3);
    let (aa, psi) = (0.5, -0.7);
    let p = params(
        omega,
        beta,
        zeta,
        vec![group(0.0, r, gamma, phi, vec![harm(2, aa, psi)])],
        vec![harm(1, pa, chi)],
    );
    let big_w =
        pa / ((beta * beta - omega * omega).powi(2) + (2.0 * zeta * beta * omega).powi(2)).sqrt();
    let theta = (2.0 * zeta * beta * omega).atan2(beta * beta - omega * omega);
    for i in 0..13 {
        let tau = 0.37 * i as f64 - 1.0;
        let x = all_contact_steady(&p, tau);
        let arg = omega * tau + chi - theta;
        let w = big_w * arg.cos();
        let wd = -omega * big_w * arg.sin();
        assert_close("w", x[2], w, 1e-12);
        assert_close("w'", x[3], wd, 1e-12);
        // -phi w'' = phi Omega^2 W cos(arg): a base-excitation force of phase chi - theta.
        let (z1, z1d) = one_dof(
            r,
            gamma,
            phi * omega * omega * big_w,
            omega,
            chi - theta,
            tau,
        );
        // -a(tau) = A cos(2 Omega tau + psi + pi).
        let (z2, z2d) = one_dof(r, gamma, aa, 2.0 * omega, psi + PI, tau);
        assert_close("z", x[0], -1.0 / (r * r) + z1 + z2, 1e-12);
        assert_close("z'", x[1], z1d + z2d, 1e-12);
    }
    // The amplitude of w over a period is W.
    let peak = (0..2000)
        .map(|i| all_contact_steady(&p, p.period() * i as f64 / 2000.0)[2].abs())
        .fold(0.0, f64::max);
    assert!((peak - big_w).abs() <= 1e-5 * big_w, "{peak} vs {big_w}");
}

/// (b) Two identical groups carrying `mu/2` each move like one group carrying `mu`.
#[test]
fn coupled_oracle_two_identical_half_groups_equal_one_group() {
    let act = vec![harm(1, -0.6, 0.2), harm(3, 0.25, 1.1)];
    let g = |mu: f64| group(mu, 1.1, 0.25, 0.7, act.clone());
    let shaker = vec![harm(1, 0.1, -0.4), harm(2, 0.05, 0.9)];
    let one = params(0.7, 1.9, 0.02, vec![g(0.4)], shaker.clone());
    let two = params(0.7, 1.9, 0.02, vec![g(0.2), g(0.2)], shaker);
    for i in 0..17 {
        let tau = 0.61 * i as f64;
        let x1 = all_contact_steady(&one, tau);
        let x2 = all_contact_steady(&two, tau);
        assert_close("w", x2[4], x1[2], 1e-12);
        assert_close("w'", x2[5], x1[3], 1e-12);
        for k in 0..2 {
            assert_close("z", x2[2 * k], x1[0], 1e-12);
            assert_close("z'", x2[2 * k + 1], x1[1], 1e-12);
        }
    }
}

fn assert_modes(got: &[(f64, f64)], want: &[(f64, f64)], tol: f64) {
    assert_eq!(got.len(), want.len(), "{got:?} vs {want:?}");
    for (g, w) in got.iter().zip(want) {
        assert!(
            (g.0 - w.0).abs() <= tol * w.0 && (g.1 - w.1).abs() <= tol,
            "{got:?} vs {want:?}"
        );
    }
}

/// (c) With mu = 0 the modes are the people's `(r_k, gamma_k)` and the empty structure's
/// `(beta, zeta)`.
#[test]
fn coupled_oracle_modes_with_mu_zero_are_uncoupled() {
    let p = params(
        0.8,
        2.1,
        0.04,
        vec![group(0.0, 1.3, 0.2, 1.0, vec![])],
        vec![],
    );
    assert_eq!(empty_structure_mode(&p), (2.1, 0.04));
    assert_modes(&occupied_modes(&p), &[(1.3, 0.2), (2.1, 0.04)], 1e-10);
    // Structure below the person, three groups (one with r = 1 as the reference person).
    let p = params(
        0.8,
        0.6,
        0.05,
        vec![
            group(0.0, 1.0, 0.3, 1.0, vec![]),
            group(0.0, 1.7, 0.1, 0.5, vec![]),
            group(0.0, 0.9, 0.45, -0.8, vec![]),
        ],
        vec![],
    );
    assert_modes(
        &occupied_modes(&p),
        &[(0.6, 0.05), (0.9, 0.45), (1.0, 0.3), (1.7, 0.1)],
        1e-10,
    );
    // An overdamped person (gamma = 2): two real eigenvalues -r (gamma +- sqrt(gamma^2 - 1)),
    // each reported with damping ratio 1.
    let p = params(
        0.8,
        1.5,
        0.02,
        vec![group(0.0, 1.0, 2.0, 1.0, vec![])],
        vec![],
    );
    let s = 3f64.sqrt();
    assert_modes(
        &occupied_modes(&p),
        &[(2.0 - s, 1.0), (1.5, 0.02), (2.0 + s, 1.0)],
        1e-10,
    );
}

/// (c) Undamped 2-DOF: `det = 0` is the biquadratic `s^2 - (r^2 + beta^2 + mu phi^2 r^2) s +
/// r^2 beta^2 = 0` in `s = -lambda^2`.
#[test]
fn coupled_oracle_undamped_two_dof_matches_biquadratic() {
    for &(mu, r, phi, beta) in &[
        (0.3, 1.0, 0.9, 1.2),
        (1.0, 1.4, 1.0, 0.5),
        (0.05, 1.0, 1.0, 1.0),
    ] {
        let p = params(0.8, beta, 0.0, vec![group(mu, r, 0.0, phi, vec![])], vec![]);
        let b = r * r + beta * beta + mu * phi * phi * r * r;
        let disc = (b * b - 4.0 * r * r * beta * beta).sqrt();
        let lo = (2.0 * r * r * beta * beta / (b + disc)).sqrt();
        let hi = ((b + disc) / 2.0).sqrt();
        let got = occupied_modes(&p);
        assert_modes(&got, &[(lo, 0.0), (hi, 0.0)], 1e-10);
    }
}

/// (c) A damped three-group case: the eigenvalues satisfy Vieta's relations of
/// `det(lambda^2 I + lambda C + K)`: their sum is `-tr C` and their product `det K =
/// beta^2 prod r_k^2`, both written here from the equations, not from the oracle's matrices.
/// The crowd adds mass (the structure's mode drops below beta) and damping.
#[test]
fn coupled_oracle_damped_modes_satisfy_vieta_and_the_first_order_system() {
    let groups = vec![
        group(0.3, 1.0, 0.25, 1.0, vec![]),
        group(0.2, 2.0, 0.4, 0.6, vec![]),
        group(0.1, 0.8, 0.1, -0.5, vec![]),
    ];
    let (beta, zeta) = (1.6, 0.02);
    let mut trace = 2.0 * zeta * beta;
    let mut det = beta * beta;
    for g in &groups {
        trace += 2.0 * g.gamma * g.r * (1.0 + g.mu * g.phi * g.phi);
        det *= g.r * g.r;
    }
    let p = params(0.8, beta, zeta, groups, vec![]);
    let ev = quadratic_eigenvalues(&p);
    assert_eq!(ev.len(), 8);
    let sum: (f64, f64) = ev.iter().fold((0.0, 0.0), |a, l| (a.0 + l.0, a.1 + l.1));
    assert!(
        (sum.0 + trace).abs() <= 1e-11 * trace && sum.1.abs() <= 1e-11,
        "{sum:?}"
    );
    let prod = ev.iter().fold((1.0, 0.0), |a: (f64, f64), l| {
        (a.0 * l.0 - a.1 * l.1, a.0 * l.1 + a.1 * l.0)
    });
    assert!(
        (prod.0 - det).abs() <= 1e-10 * det && prod.1.abs() <= 1e-10 * det,
        "{prod:?}"
    );
    // Each eigenvalue is one of the first-order matrix A of the vector field written in
    // (z, w) (its columns: rhs(e_j) - rhs(0), the field being affine): det(lambda I - A) is
    // at least 1e7 times smaller there than a relative distance 1e-3 away.
    let dim = p.dim();
    let zero = vec![0.0; dim];
    let b = fixed_mode_rhs(&p, 0.0, &zero, &[true; 3]);
    let cols: Vec<Vec<f64>> = (0..dim)
        .map(|j| {
            let mut e = zero.clone();
            e[j] = 1.0;
            let f = fixed_mode_rhs(&p, 0.0, &e, &[true; 3]);
            f.iter().zip(&b).map(|(a, c)| a - c).collect()
        })
        .collect();
    let det_at = |l: Cx| {
        complex_det(
            (0..dim)
                .map(|i| {
                    (0..dim)
                        .map(|j| {
                            let d = if i == j { l } else { Cx::ZERO };
                            d - Cx::new(cols[j][i], 0.0)
                        })
                        .collect()
                })
                .collect(),
        )
        .abs()
    };
    for &(re, im) in &ev {
        let l = Cx::new(re, im);
        let near = l + Cx::new(1e-3 * l.abs(), 0.0);
        assert!(det_at(l) <= 1e-7 * det_at(near), "{l:?}");
    }
    let modes = occupied_modes(&p);
    assert_eq!(modes.len(), 4, "{modes:?}");
    assert!(modes.iter().all(|m| m.1 > 0.0 && m.1 < 1.0), "{modes:?}");
}

/// (d) Without forcing the steady state is docs/model.md's static equilibrium `z_k = -1/r_k^2`
/// (`f_k = -1`), `w = -sum mu_k phi_k / beta^2`; with forcing it is its mean over a period.
#[test]
fn coupled_oracle_static_part_is_the_equilibrium() {
    let groups = vec![
        group(0.3, 1.0, 0.25, 1.0, vec![]),
        group(0.2, 2.0, 0.4, 0.6, vec![]),
        group(0.7, 0.8, 0.1, -0.5, vec![]),
    ];
    let (beta, zeta) = (1.6, 0.02);
    let w_eq = -groups.iter().map(|g| g.mu * g.phi).sum::<f64>() / (beta * beta);
    let mut eq: Vec<f64> = groups
        .iter()
        .flat_map(|g| [-1.0 / (g.r * g.r), 0.0])
        .collect();
    eq.extend([w_eq, 0.0]);
    let p = params(0.8, beta, zeta, groups.clone(), vec![]);
    for tau in [0.0, 1.3, -7.0] {
        let x = all_contact_steady(&p, tau);
        for (a, b) in x.iter().zip(&eq) {
            assert_close("equilibrium", *a, *b, 1e-13);
        }
        // The leg force is one body weight and no power flows at rest.
        for (k, g) in groups.iter().enumerate() {
            assert_close(
                "h",
                g.r * g.r * x[2 * k] + 2.0 * g.gamma * g.r * x[2 * k + 1],
                -1.0,
                1e-13,
            );
        }
        assert!(power(&p, tau, &x, &[true; 3]).abs() <= 1e-14);
    }
    // Forced: the mean over one period of N samples (harmonics below N average out exactly).
    let mut forced = groups;
    forced[0].actuator = vec![harm(1, -1.2, 0.3), harm(2, 0.4, 0.0)];
    forced[2].actuator = vec![harm(3, 0.7, 2.0)];
    let p = params(0.8, beta, zeta, forced, vec![harm(1, 0.2, 1.0)]);
    let n = 16;
    let mut mean = vec![0.0; p.dim()];
    for i in 0..n {
        let x = all_contact_steady(&p, 0.3 + p.period() * i as f64 / n as f64);
        for (m, v) in mean.iter_mut().zip(&x) {
            *m += v / n as f64;
        }
    }
    for (a, b) in mean.iter().zip(&eq) {
        assert_close("mean", *a, *b, 1e-13);
    }
}

fn two_group_forced() -> CoupledParams {
    params(
        0.75,
        1.4,
        0.03,
        vec![
            group(
                0.4,
                1.0,
                0.25,
                1.0,
                vec![harm(1, -0.9, 0.4), harm(2, 0.3, -1.0)],
            ),
            group(0.15, 1.6, 0.35, 0.7, vec![harm(1, 0.5, 2.2)]),
        ],
        vec![harm(1, 0.12, -0.2), harm(3, 0.05, 0.5)],
    )
}

/// The steady state of the frequency-response solve (in `q = (u, w)`) stays on itself under a
/// fine RK4 of the vector field written in `(z, w)`.
#[test]
fn coupled_oracle_steady_state_is_invariant_under_rk4() {
    let p = two_group_forced();
    let tau0 = 0.4;
    let steps = 8000;
    let dt = 2.0 * p.period() / steps as f64;
    let traj = rk4_fixed_mode(
        &p,
        &[true, true],
        tau0,
        &all_contact_steady(&p, tau0),
        dt,
        steps,
    );
    for i in [steps / 4, steps / 2, steps] {
        let want = all_contact_steady(&p, tau0 + i as f64 * dt);
        for (a, b) in traj[i].iter().zip(&want) {
            assert_close("steady vs rk4", *a, *b, 1e-9);
        }
    }
}

fn modes() -> [[bool; 2]; 4] {
    [[true, true], [false, false], [true, false], [false, true]]
}

/// `power` is `grad E . x'`: checked pointwise (central differences of the quadratic `E` are
/// exact up to rounding) in every mode of two groups, with actuators and a shaker.
#[test]
fn coupled_oracle_power_is_the_rate_of_energy_pointwise() {
    let p = two_group_forced();
    let states = [
        vec![-0.8, 0.3, -0.2, -0.5, 0.1, 0.7],
        vec![0.4, -1.1, -0.6, 0.9, -0.3, -0.2],
        vec![-1.5, 2.0, 0.2, 0.1, 0.25, 1.3],
    ];
    for mode in modes() {
        for (i, x) in states.iter().enumerate() {
            let tau = 0.9 * i as f64 + 0.2;
            let rhs = fixed_mode_rhs(&p, tau, x, &mode);
            let eps = 1e-3;
            let mut rate = 0.0;
            for j in 0..x.len() {
                let mut xp = x.clone();
                let mut xm = x.clone();
                xp[j] += eps;
                xm[j] -= eps;
                let g = (energy(&p, tau, &xp, &mode) - energy(&p, tau, &xm, &mode)) / (2.0 * eps);
                rate += g * rhs[j];
            }
            assert_close("grad E . f", power(&p, tau, x, &mode), rate, 1e-10);
        }
    }
}

/// `power` is `dE/dtau` along a fine RK4 solution with one mode held fixed: a five-point
/// derivative of `E` along the samples matches it, and `E(end) - E(start)` matches the
/// Simpson integral of it. In contact, in flight, and mixed; actuators and a shaker present.
#[test]
fn coupled_oracle_power_matches_energy_rate_along_rk4() {
    let p = two_group_forced();
    let x0 = vec![-0.9, 0.4, -0.3, -0.6, 0.05, 0.5];
    let tau0 = 0.3;
    let dt = 1e-3;
    let steps = 3000;
    for mode in modes() {
        let traj = rk4_fixed_mode(&p, &mode, tau0, &x0, dt, steps);
        let e: Vec<f64> = traj
            .iter()
            .enumerate()
            .map(|(i, x)| energy(&p, tau0 + i as f64 * dt, x, &mode))
            .collect();
        let pw: Vec<f64> = traj
            .iter()
            .enumerate()
            .map(|(i, x)| power(&p, tau0 + i as f64 * dt, x, &mode))
            .collect();
        let mut worst = 0.0f64;
        for i in 2..steps - 1 {
            let d = (e[i - 2] - 8.0 * e[i - 1] + 8.0 * e[i + 1] - e[i + 2]) / (12.0 * dt);
            worst = worst.max(rel(d, pw[i]));
        }
        assert!(
            worst <= 1e-8,
            "mode {mode:?}: dE/dtau vs power, rel {worst:e}"
        );
        let simpson: f64 = (0..steps / 2)
            .map(|j| dt / 3.0 * (pw[2 * j] + 4.0 * pw[2 * j + 1] + pw[2 * j + 2]))
            .sum();
        assert_close("E balance", e[steps] - e[0], simpson, 1e-9);
        // The balance is not trivial: energy does change in this window.
        assert!((e[steps] - e[0]).abs() > 1e-2, "mode {mode:?}");
    }
}

/// The sign of the actuator's power: a compressive actuator (`a < 0`) on an extending leg
/// (`z' > 0`) puts energy in.
#[test]
fn coupled_oracle_compressive_actuator_on_extending_leg_does_positive_work() {
    let p = params(
        1.0,
        1.5,
        0.0,
        vec![group(0.5, 1.0, 0.0, 1.0, vec![harm(1, -1.0, 0.0)])],
        vec![],
    );
    // At tau = 0, a = -1; z' = 0.5 and w' = 0: power = -mu a z' = 0.25.
    let x = [-1.0, 0.5, 0.0, 0.0];
    assert_close("actuator power", power(&p, 0.0, &x, &[true]), 0.25, 1e-15);
    assert_eq!(power(&p, 0.0, &x, &[false]), 0.0);
}

/// Many groups (a crowd of 8 and the maximum of 16): the root finder still returns `2N`
/// eigenvalues, each a root of `det(lambda I - A)` of the first-order field in `(z, w)`, and
/// they sum to `-tr A`.
#[test]
fn coupled_oracle_modes_of_large_crowds() {
    for count in [8usize, 16] {
        let groups: Vec<Group> = (0..count)
            .map(|k| {
                let t = k as f64 / count as f64;
                group(
                    0.6 / count as f64,
                    0.8 + 1.5 * t,
                    0.25 + 0.15 * t,
                    1.0 - 0.5 * t,
                    vec![],
                )
            })
            .collect();
        let p = params(0.8, 1.5, 0.02, groups, vec![]);
        let dim = p.dim();
        let all = vec![true; count];
        let zero = vec![0.0; dim];
        let b = fixed_mode_rhs(&p, 0.0, &zero, &all);
        let cols: Vec<Vec<f64>> = (0..dim)
            .map(|j| {
                let mut e = zero.clone();
                e[j] = 1.0;
                let f = fixed_mode_rhs(&p, 0.0, &e, &all);
                f.iter().zip(&b).map(|(a, c)| a - c).collect()
            })
            .collect();
        let trace: f64 = (0..dim).map(|i| cols[i][i]).sum();
        let det_at = |l: Cx| {
            complex_det(
                (0..dim)
                    .map(|i| {
                        (0..dim)
                            .map(|j| {
                                let d = if i == j { l } else { Cx::ZERO };
                                d - Cx::new(cols[j][i], 0.0)
                            })
                            .collect()
                    })
                    .collect(),
            )
            .abs()
        };
        let ev = quadratic_eigenvalues(&p);
        assert_eq!(ev.len(), dim);
        let sum: f64 = ev.iter().map(|l| l.0).sum();
        assert!(
            (sum - trace).abs() <= 1e-9 * trace.abs(),
            "{count}: {sum} vs {trace}"
        );
        for &(re, im) in &ev {
            let l = Cx::new(re, im);
            let near = l + Cx::new(1e-3 * l.abs(), 0.0);
            assert!(det_at(l) <= 1e-6 * det_at(near), "{count}: {l:?}");
        }
        let modes = occupied_modes(&p);
        assert_eq!(modes.len(), count + 1, "{modes:?}");
    }
}
