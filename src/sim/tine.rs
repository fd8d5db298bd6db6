//! Söhne's tine model (MODEL §8.5) and the row totals of §8.6.

/// Soil and tool constants of one tine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TineSoil {
    /// Cohesion c_* [Pa] (virgin, or the two-pass rut value).
    pub cohesion_pa: f64,
    /// Density ρ_t = γ_s/g [kg/m³] (always virgin).
    pub density_kg_m3: f64,
    pub friction_angle_rad: f64,
    /// Soil–tine friction μ.
    pub tine_friction: f64,
}

/// Horizontal and vertical force magnitudes on one tine [N] (positive = resisting forward
/// motion, and pulling the tine down).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TineForce {
    pub x: f64,
    pub z: f64,
}

/// The angle terms of Söhne's model (MODEL §8.5): they depend only on the tine angle δ, the
/// soil friction angle φ and the tine friction μ, so all tines of a row share them (its normal
/// and rut tines differ only in depth and cohesion, §8.6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TineAngles {
    sin_b: f64,
    sin_d: f64,
    cos_d: f64,
    sin_db: f64,
    cos_db: f64,
    /// (cos δ − μ sin δ)/(sin δ + μ cos δ).
    tool_ratio: f64,
    /// sin β + tan φ cos β.
    shear_term: f64,
    /// Z.
    z: f64,
}

/// The terms of Söhne's model that depend only on the soil friction angle φ (MODEL §8.5): the
/// shear angle β = (90° − φ)/2 and what follows from it, the same for every tine and step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TineShear {
    sin_b: f64,
    cos_b: f64,
    /// sin β + tan φ cos β.
    shear_term: f64,
    /// (cos β − tan φ sin β)/(sin β + tan φ cos β), the soil part of Z.
    soil_ratio: f64,
}

impl TineShear {
    pub fn new(soil: &TineSoil) -> Self {
        let phi = soil.friction_angle_rad;
        // Shear angle β = (90° − φ)/2.
        let beta = (std::f64::consts::FRAC_PI_2 - phi) / 2.0;
        let (sin_b, cos_b) = beta.sin_cos();
        // tan φ = cot 2β.
        let tan_phi = (cos_b * cos_b - sin_b * sin_b) / (2.0 * sin_b * cos_b);
        let shear_term = sin_b + tan_phi * cos_b;
        TineShear {
            sin_b,
            cos_b,
            shear_term,
            soil_ratio: (cos_b - tan_phi * sin_b) / shear_term,
        }
    }
}

impl TineAngles {
    /// For the effective tine angle `angle` [rad] in `soil` (its friction angle and μ).
    pub fn new(angle: f64, soil: &TineSoil) -> Self {
        Self::with_shear(angle, &TineShear::new(soil), soil.tine_friction)
    }

    /// For the effective tine angle `angle` [rad], the soil's shear terms and tine friction μ.
    pub fn with_shear(angle: f64, shear: &TineShear, mu: f64) -> Self {
        Self::with_shear_sin_cos(super::fastmath::sin_cos(angle), shear, mu)
    }

    /// [`TineAngles::with_shear`] for the sine and cosine of the tine angle δ.
    pub fn with_shear_sin_cos((sin_d, cos_d): (f64, f64), shear: &TineShear, mu: f64) -> Self {
        let (sin_b, cos_b) = (shear.sin_b, shear.cos_b);
        let sin_db = sin_d * cos_b + cos_d * sin_b;
        let cos_db = cos_d * cos_b - sin_d * sin_b;
        let tool_ratio = (cos_d - mu * sin_d) / (sin_d + mu * cos_d);
        let z = shear.soil_ratio + tool_ratio;
        TineAngles {
            sin_b,
            sin_d,
            cos_d,
            sin_db,
            cos_db,
            tool_ratio,
            shear_term: shear.shear_term,
            z,
        }
    }
}

/// Söhne's draft force of one tine at working `depth` [m], tine speed `speed` [m/s] and effective
/// tine angle `angle` [rad] (MODEL §8.5). Zero when the tine is out of the soil.
pub fn draft_force(
    depth: f64,
    speed: f64,
    angle: f64,
    width: f64,
    length: f64,
    soil: &TineSoil,
    g: f64,
) -> TineForce {
    draft_force_with(
        &TineAngles::new(angle, soil),
        depth,
        speed,
        width,
        length,
        soil,
        g,
    )
}

/// [`draft_force`] with the angle terms computed beforehand; `soil` must have the friction
/// angle and tine friction `angles` was made with (its cohesion may differ, as in a rut).
pub fn draft_force_with(
    angles: &TineAngles,
    depth: f64,
    speed: f64,
    width: f64,
    length: f64,
    soil: &TineSoil,
    g: f64,
) -> TineForce {
    if depth < 0.0 {
        return TineForce::default();
    }
    let a = angles;
    let effective_depth = depth * a.sin_db / a.sin_b;
    let l1 = depth * a.cos_db / a.sin_b;
    let l2 = effective_depth * a.sin_d / a.cos_d;
    let soil_mass = soil.density_kg_m3 * effective_depth * width * (length + (l1 + l2) / 2.0);
    let cohesion_force = soil.cohesion_pa * width * depth / a.sin_b;
    let acceleration_force =
        soil.density_kg_m3 * width * depth * speed * speed * a.sin_d / a.sin_db;
    let x = soil_mass * g / a.z + (acceleration_force + cohesion_force) / (a.z * a.shear_term);
    TineForce {
        x,
        z: x * a.tool_ratio,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_angle_terms_give_the_same_force() {
        let soil = TineSoil {
            cohesion_pa: 6100.0,
            density_kg_m3: 16324.0 / 9.81,
            friction_angle_rad: 26.6f64.to_radians(),
            tine_friction: 0.35,
        };
        let rut = TineSoil {
            cohesion_pa: 4000.0,
            ..soil
        };
        let angles = TineAngles::new(0.485112, &soil);
        for (depth, s) in [(0.1, &soil), (0.07, &rut), (-0.01, &rut)] {
            assert_eq!(
                draft_force_with(&angles, depth, 2.2, 0.02, 0.25, s, 9.81),
                draft_force(depth, 2.2, 0.485112, 0.02, 0.25, s, 9.81)
            );
        }
    }
}
