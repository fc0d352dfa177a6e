//! Scalar maps of the principal curvatures, shared by the graph stage (edge weights) and later
//! stages (region statistics), so they are defined in exactly one place.
//!
//! Convention: `kmax ≥ kmin`, positive on convex surfaces with outward normals. Before a map is
//! applied, curvatures are made dimensionless by multiplying with the mesh's
//! [`characteristic_length`], so scaling a mesh does not change any map value.

use morphoseg_mesh::Mesh;

/// A scalar function of `(kmax, kmin)`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum CurvatureMap {
    /// Mean curvature H = (k1 + k2) / 2.
    Mean,
    /// Gaussian curvature K = k1 · k2.
    Gaussian,
    /// Deviation from flatness D = sqrt(4H² − 2K) = sqrt(k1² + k2²).
    Deviation,
    /// Hinv = π/2 − arctan(H): high on concave regions, low on convex ones.
    InverseMean,
    /// M = max(k1², k2²).
    MaxSquared,
    /// Koenderink's shape index (2/π) · arctan((k1 + k2) / (k1 − k2)) in [−1, 1]: +1 caps,
    /// 0 saddles, −1 cups; umbilics take ±1 by the sign of H (0 when flat).
    ShapeIndex,
    /// Koenderink's curvedness sqrt((k1² + k2²) / 2).
    Curvedness,
    /// π/2 − arctan(k2) on the minimal curvature: high on concave creases ("minima rule").
    InverseMinimal,
    /// −k2: high where the surface bends most concavely.
    NegativeMinimal,
    /// max(0, −k2): the concave part of −k2, a zero plateau over convex regions (the default
    /// edge map, measured on the Princeton benchmark subset).
    #[default]
    ConcaveMinimal,
}

impl CurvatureMap {
    /// Every map, in a fixed order.
    pub const ALL: [Self; 10] = [
        Self::Mean,
        Self::Gaussian,
        Self::Deviation,
        Self::InverseMean,
        Self::MaxSquared,
        Self::ShapeIndex,
        Self::Curvedness,
        Self::InverseMinimal,
        Self::NegativeMinimal,
        Self::ConcaveMinimal,
    ];

    /// The map's short name, as used on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Mean => "h",
            Self::Gaussian => "k",
            Self::Deviation => "d",
            Self::InverseMean => "hinv",
            Self::MaxSquared => "m",
            Self::ShapeIndex => "si",
            Self::Curvedness => "c",
            Self::InverseMinimal => "k2inv",
            Self::NegativeMinimal => "negk2",
            Self::ConcaveMinimal => "negk2c",
        }
    }

    /// The map of a short name.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Every map's name, for messages: `h, k, d, …`.
    #[must_use]
    pub fn names() -> String {
        let names: Vec<&str> = Self::ALL.iter().map(|m| m.name()).collect();
        names.join(", ")
    }

    /// Value of the map for dimensionless principal curvatures `k1 ≥ k2`.
    #[must_use]
    pub fn apply(self, k1: f64, k2: f64) -> f64 {
        let h = 0.5 * (k1 + k2);
        match self {
            Self::Mean => h,
            Self::Gaussian => k1 * k2,
            Self::Deviation => (4.0 * h * h - 2.0 * k1 * k2).max(0.0).sqrt(),
            Self::InverseMean => std::f64::consts::FRAC_PI_2 - h.atan(),
            Self::MaxSquared => (k1 * k1).max(k2 * k2),
            Self::ShapeIndex => {
                let spread = k1 - k2;
                if spread > 0.0 {
                    std::f64::consts::FRAC_2_PI * ((k1 + k2) / spread).atan()
                } else if h == 0.0 {
                    0.0
                } else {
                    h.signum()
                }
            }
            Self::Curvedness => (0.5 * (k1 * k1 + k2 * k2)).sqrt(),
            Self::InverseMinimal => std::f64::consts::FRAC_PI_2 - k2.atan(),
            Self::NegativeMinimal => -k2,
            Self::ConcaveMinimal => (-k2).max(0.0),
        }
    }
}

/// The length curvatures are measured in: the radius of the sphere with the mesh's surface
/// area, sqrt(area / 4π). A unit sphere has length 1, so its curvatures stay 1. Returns 1 for
/// a mesh without area.
#[must_use]
pub fn characteristic_length(mesh: &Mesh) -> f64 {
    characteristic_length_of_area(mesh.area())
}

/// [`characteristic_length`] of a surface of total area `area` (for callers that already
/// summed the face areas, in face order).
#[must_use]
pub fn characteristic_length_of_area(area: f64) -> f64 {
    let length = (area / (4.0 * std::f64::consts::PI)).sqrt();
    if length > 0.0 && length.is_finite() {
        length
    } else {
        1.0
    }
}

impl std::fmt::Display for CurvatureMap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for CurvatureMap {
    type Err = String;

    fn from_str(name: &str) -> Result<Self, String> {
        Self::from_name(name)
            .ok_or_else(|| format!("unknown map `{name}` (one of {})", Self::names()))
    }
}

impl serde::Serialize for CurvatureMap {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for CurvatureMap {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let name = <std::borrow::Cow<'de, str>>::deserialize(deserializer)?;
        name.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::CurvatureMap;

    #[test]
    fn hand_checked_values() {
        use CurvatureMap::*;
        let (k1, k2) = (3.0, -1.0);
        assert_eq!(Mean.apply(k1, k2), 1.0);
        assert_eq!(Gaussian.apply(k1, k2), -3.0);
        assert_eq!(Deviation.apply(k1, k2), 10f64.sqrt());
        assert_eq!(InverseMean.apply(k1, k2), std::f64::consts::FRAC_PI_4);
        assert_eq!(MaxSquared.apply(k1, k2), 9.0);
        assert!(
            (ShapeIndex.apply(k1, k2) - std::f64::consts::FRAC_2_PI * 0.5f64.atan()).abs() < 1e-15
        );
        assert_eq!(Curvedness.apply(k1, k2), 5f64.sqrt());
        assert_eq!(
            InverseMinimal.apply(k1, k2),
            std::f64::consts::FRAC_PI_2 + std::f64::consts::FRAC_PI_4
        );
        assert_eq!(NegativeMinimal.apply(k1, k2), 1.0);
        assert_eq!(ConcaveMinimal.apply(k1, k2), 1.0);
        assert_eq!(ConcaveMinimal.apply(2.0, 0.5), 0.0);
        assert_eq!(ShapeIndex.apply(1.0, 1.0), 1.0);
        assert_eq!(ShapeIndex.apply(-2.0, -2.0), -1.0);
        assert_eq!(ShapeIndex.apply(1.0, -1.0), 0.0);
        assert_eq!(ShapeIndex.apply(0.0, 0.0), 0.0);
        // Concave is high, convex low.
        assert!(InverseMean.apply(-1.0, -1.0) > InverseMean.apply(1.0, 1.0));
        for map in CurvatureMap::ALL {
            assert_eq!(CurvatureMap::from_name(map.name()), Some(map));
        }
    }
}
