//! Isotropic linear elastic material shared by the wheel and the rails.

use serde::{Deserialize, Serialize};

/// Steel as the paper gives it (section 2.5): E = 2.1e11 Pa, ν = 0.3, ρ = 7800 kg/m³.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Young's modulus E, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio ν.
    pub poisson_ratio: f64,
    /// Density ρ, kg/m³.
    pub density: f64,
}

impl Material {
    /// Shear modulus G = E / (2 (1 + ν)).
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Hertz's contact modulus E* = E / (2 (1 − ν²)) of two bodies of this
    /// material (wheel and rail).
    pub fn contact_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 - self.poisson_ratio * self.poisson_ratio))
    }

    /// Lamé's first parameter λ = E ν / ((1 + ν)(1 − 2ν)).
    pub fn lame_lambda(&self) -> f64 {
        let (e, nu) = (self.youngs_modulus, self.poisson_ratio);
        e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
    }
}

impl Default for Material {
    fn default() -> Self {
        Material { youngs_modulus: 2.1e11, poisson_ratio: 0.3, density: 7800.0 }
    }
}
