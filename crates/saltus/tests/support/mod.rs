//! Independent oracles. Nothing here calls the library's flow or event code (but [`paper`], a
//! convenience named as such): the equations are written again from `docs/model.md`.

#![allow(dead_code)]

pub mod builders;
pub mod coupled_oracle;
pub mod paper;
pub mod rk4;

/// `exp(B)` of a small dense matrix by scaling and squaring of a degree-24 Taylor series.
pub fn expm<const N: usize>(b: [[f64; N]; N]) -> [[f64; N]; N] {
    let norm: f64 = b
        .iter()
        .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut squarings = 0;
    let mut scale = 1.0;
    while norm * scale > 0.25 {
        scale *= 0.5;
        squarings += 1;
    }
    let a: [[f64; N]; N] = std::array::from_fn(|i| std::array::from_fn(|j| b[i][j] * scale));
    let mut result = identity::<N>();
    let mut term = identity::<N>();
    for k in 1..=24 {
        term = matmul(&term, &a);
        for row in term.iter_mut() {
            for x in row.iter_mut() {
                *x /= k as f64;
            }
        }
        for i in 0..N {
            for j in 0..N {
                result[i][j] += term[i][j];
            }
        }
    }
    for _ in 0..squarings {
        result = matmul(&result, &result);
    }
    result
}

pub fn identity<const N: usize>() -> [[f64; N]; N] {
    std::array::from_fn(|i| std::array::from_fn(|j| if i == j { 1.0 } else { 0.0 }))
}

pub fn matmul<const N: usize>(a: &[[f64; N]; N], b: &[[f64; N]; N]) -> [[f64; N]; N] {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..N).map(|k| a[i][k] * b[k][j]).sum()))
}

/// The contact phase as an autonomous linear system in `X = (z, z', cos Omega tau,
/// sin Omega tau, 1)`: `X' = B X`. Returns `(z, z')` at `tau0 + t` and the 2x2 block of
/// `exp(B t)` that is the state-transition matrix.
pub fn contact_by_expm(
    gamma: f64,
    omega: f64,
    eta: f64,
    tau0: f64,
    x0: [f64; 2],
    t: f64,
) -> ([f64; 2], [[f64; 2]; 2]) {
    let a = eta * omega * omega;
    let b = [
        [0.0, 1.0, 0.0, 0.0, 0.0],
        [-1.0, -2.0 * gamma, a, 0.0, -1.0],
        [0.0, 0.0, 0.0, -omega, 0.0],
        [0.0, 0.0, omega, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0],
    ];
    let bt: [[f64; 5]; 5] = std::array::from_fn(|i| std::array::from_fn(|j| b[i][j] * t));
    let e = expm(bt);
    let x = [
        x0[0],
        x0[1],
        (omega * tau0).cos(),
        (omega * tau0).sin(),
        1.0,
    ];
    let out = |i: usize| (0..5).map(|j| e[i][j] * x[j]).sum::<f64>();
    ([out(0), out(1)], [[e[0][0], e[0][1]], [e[1][0], e[1][1]]])
}

/// Relative-or-absolute distance `|a - b| / max(1, |b|)`.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}
