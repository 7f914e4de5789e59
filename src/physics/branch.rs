//! The branch junction: a zero-length spring tying the daughter's minus end to a point of the
//! mother, E = k_l/2·|y0 − m|² with m = (1 − u)·x_j + u·x_{j+1}, and an angular spring holding
//! the angle θ between the mother's segment and the daughter's first segment at θ0,
//! E = k_θ/2·(θ − θ0)². The spring is linear; the angular term is linearised in θ each step
//! (Gauss–Newton stiffness k_θ·∇θ ∇θᵀ, positive semi-definite).

use nalgebra::Vector3;

/// Angle (rad) between the directions x0→x1 and y0→y1, and its gradient with respect to
/// (x0, x1, y0, y1). The gradient is zero where the angle is 0 or π (not differentiable).
pub fn angle_and_gradient(
    x0: &Vector3<f64>,
    x1: &Vector3<f64>,
    y0: &Vector3<f64>,
    y1: &Vector3<f64>,
) -> (f64, [Vector3<f64>; 4]) {
    let a = x1 - x0;
    let b = y1 - y0;
    let (la, lb) = (a.norm(), b.norm());
    let ta = a / la;
    let tb = b / lb;
    let c = ta.dot(&tb).clamp(-1.0, 1.0);
    let theta = libm::acos(c);
    let sin = libm::sqrt((1.0 - c * c).max(0.0));
    if sin < 1e-9 {
        return (theta, [Vector3::zeros(); 4]);
    }
    // dθ/dc = −1/sin θ; dc/da = (tb − c·ta)/|a|; dc/db = (ta − c·tb)/|b|
    let ga = (tb - ta * c) * (-1.0 / (sin * la));
    let gb = (ta - tb * c) * (-1.0 / (sin * lb));
    (theta, [-ga, ga, -gb, gb])
}

/// Angular-spring energy (pN·µm) for stiffness `k` (pN·µm/rad) and rest angle `theta0` (rad).
pub fn angular_energy(
    x0: &Vector3<f64>,
    x1: &Vector3<f64>,
    y0: &Vector3<f64>,
    y1: &Vector3<f64>,
    k: f64,
    theta0: f64,
) -> f64 {
    let (theta, _) = angle_and_gradient(x0, x1, y0, y1);
    0.5 * k * (theta - theta0) * (theta - theta0)
}

/// Angular-spring forces on (x0, x1, y0, y1), −∇ of [`angular_energy`].
pub fn angular_forces(
    x0: &Vector3<f64>,
    x1: &Vector3<f64>,
    y0: &Vector3<f64>,
    y1: &Vector3<f64>,
    k: f64,
    theta0: f64,
) -> [Vector3<f64>; 4] {
    let (theta, g) = angle_and_gradient(x0, x1, y0, y1);
    g.map(|gi| gi * (-k * (theta - theta0)))
}
