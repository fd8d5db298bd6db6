//! Geometry and kinematics of robot, hitch and harrow (MODEL §3).

/// A point or vector in the world x–z plane.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Vec2 {
    pub x: f64,
    pub z: f64,
}

impl Vec2 {
    pub const fn new(x: f64, z: f64) -> Self {
        Vec2 { x, z }
    }
}

impl std::ops::Add for Vec2 {
    type Output = Vec2;
    #[inline]
    fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.z + o.z)
    }
}

impl std::ops::Sub for Vec2 {
    type Output = Vec2;
    #[inline]
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.z - o.z)
    }
}

/// Body-to-world rotation R(θ) of a body-fixed offset, positive pitch = nose down (MODEL §0.1).
#[derive(Debug, Clone, Copy)]
pub struct Rotation {
    sin: f64,
    cos: f64,
}

impl Rotation {
    #[inline]
    pub fn new(pitch: f64) -> Self {
        let (sin, cos) = super::fastmath::sin_cos(pitch);
        Rotation { sin, cos }
    }
    #[inline]
    pub fn apply(&self, p: Vec2) -> Vec2 {
        Vec2::new(
            self.cos * p.x + self.sin * p.z,
            -self.sin * p.x + self.cos * p.z,
        )
    }
}

/// Velocity of a point at offset `r` from a reference point moving at `v` with pitch rate
/// `omega` (MODEL §0.1).
#[inline]
pub fn point_velocity(v: Vec2, omega: f64, r: Vec2) -> Vec2 {
    Vec2::new(v.x + omega * r.z, v.z - omega * r.x)
}

/// A wheel's bottom point and its velocity (MODEL §3.1, §3.3).
#[derive(Debug, Clone, Copy, Default)]
pub struct WheelPoint {
    pub bottom: Vec2,
    pub velocity: Vec2,
}

/// Bottom point of a wheel with centre `centre` and radius `radius`: vertically below the
/// centre in the world frame, moving with the body about `origin`.
#[inline]
pub fn wheel_point(
    centre: Vec2,
    radius: f64,
    origin: Vec2,
    v_origin: Vec2,
    omega: f64,
) -> WheelPoint {
    let bottom = Vec2::new(centre.x, centre.z - radius);
    WheelPoint {
        bottom,
        velocity: point_velocity(v_origin, omega, bottom - origin),
    }
}

/// One tine row's geometry at an instant (MODEL §3.4).
#[derive(Debug, Clone, Copy, Default)]
pub struct TineRowPose {
    pub tip: Vec2,
    pub top: Vec2,
    /// sin δ and cos δ of the effective tine angle δ (all the tine model uses of it).
    pub angle_sin_cos: (f64, f64),
    /// Tip velocity (x is the tine speed of the Söhne model).
    pub tip_velocity: Vec2,
    /// Force application point M.
    pub force_point: Vec2,
}

/// Pose of a tine row from its tip and top points; `reference_angle` selects δ = arcsin(slope)
/// (MODEL §3.4, D5) over the geometric δ = −atan(slope).
pub fn tine_row_pose(
    tip: Vec2,
    top: Vec2,
    tip_velocity: Vec2,
    reference_angle: bool,
) -> TineRowPose {
    let slope = (tip.z - top.z) / (tip.x - top.x);
    // sin δ and cos δ straight from the slope, without δ itself: δ = −arcsin(slope) has
    // sin δ = −slope, δ = −arctan(slope) has sin δ = −slope/√(1 + slope²) (cos δ ≥ 0 for both).
    let angle_sin_cos = if reference_angle {
        (-slope, (1.0 - slope * slope).sqrt())
    } else {
        let cos = 1.0 / (1.0 + slope * slope).sqrt();
        (-slope * cos, cos)
    };
    let force_point = if top.z >= 0.0 {
        // Half-way between the tip and the original ground, on the tine line.
        let z = tip.z / 2.0;
        let intercept = tip.z - slope * tip.x;
        Vec2::new((z - intercept) / slope, z)
    } else {
        Vec2::new(0.5 * (tip.x + top.x), 0.5 * (tip.z + top.z))
    };
    TineRowPose {
        tip,
        top,
        angle_sin_cos,
        tip_velocity,
        force_point,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_tine_angle_is_arcsin_of_tan() {
        // MODEL §3.4: at zero pitch δ = arcsin(tan 25°) = 0.485112 rad.
        let d0 = 25f64.to_radians();
        let tip = Vec2::new(-0.973423, -0.374);
        let top = Vec2::new(-1.2, -0.374 + 0.25 * d0.sin());
        let tip = Vec2::new(-1.2 + 0.25 * d0.cos(), tip.z);
        let p = tine_row_pose(tip, top, Vec2::default(), true);
        let angle = |p: &TineRowPose| p.angle_sin_cos.0.atan2(p.angle_sin_cos.1);
        assert!((angle(&p) - 0.485112).abs() < 1e-6);
        let (sin, cos) = p.angle_sin_cos;
        assert!((sin * sin + cos * cos - 1.0).abs() < 1e-15);
        let q = tine_row_pose(tip, top, Vec2::default(), false);
        assert!((angle(&q) - d0).abs() < 1e-12);
        assert!((q.angle_sin_cos.0 - d0.sin()).abs() < 1e-15);
        // Top below ground ⇒ force at the tine centre.
        assert!((p.force_point.z - 0.5 * (tip.z + top.z)).abs() < 1e-12);
    }

    #[test]
    fn force_point_is_half_the_buried_depth_when_the_top_is_above_ground() {
        let tip = Vec2::new(0.0, -0.06);
        let top = Vec2::new(-0.1, 0.04);
        let p = tine_row_pose(tip, top, Vec2::default(), true);
        assert!((p.force_point.z + 0.03).abs() < 1e-12);
        // On the line from top to tip: x = −0.03 at z = −0.03.
        assert!((p.force_point.x + 0.03).abs() < 1e-12);
    }

    #[test]
    fn rotation_is_nose_down_positive() {
        let r = Rotation::new(0.1);
        let front = r.apply(Vec2::new(1.0, 0.0));
        assert!(
            front.z < 0.0,
            "a point ahead of the CoG moves down for positive pitch"
        );
        let v = point_velocity(Vec2::new(1.0, 0.0), 2.0, Vec2::new(0.5, -0.3));
        assert!((v.x - (1.0 - 0.6)).abs() < 1e-12 && (v.z + 1.0).abs() < 1e-12);
    }
}
