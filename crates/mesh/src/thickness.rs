//! Local thickness (the Shape Diameter Function) at a sample of faces: what the thickness stage
//! computes and the component tree's contrast reads.

use crate::{InvariantError, check_len};

/// Local thickness at sampled faces of the working mesh; empty when no term uses it.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "wincode", derive(wincode::SchemaWrite, wincode::SchemaRead))]
pub struct Thickness {
    /// Faces of the mesh it was measured on (ascending): sampled faces whose rays found the
    /// other side.
    pub faces: Vec<u32>,
    /// The shape diameter of each of `faces`, in the mesh's units (finite, > 0).
    pub diameter: Vec<f64>,
    /// Faces of that mesh.
    pub face_count: u32,
}

impl Thickness {
    /// Checks every invariant a decoded value must hold before anyone uses it.
    pub fn validate(&self) -> Result<(), InvariantError> {
        check_len("diameter", self.faces.len(), self.diameter.len())?;
        if let Some(i) = self.faces.windows(2).position(|w| w[0] >= w[1]) {
            return Err(InvariantError::Other(format!(
                "thickness sample {}: face {} does not follow face {}",
                i + 1,
                self.faces[i + 1],
                self.faces[i]
            )));
        }
        if let Some(&f) = self.faces.last()
            && f >= self.face_count
        {
            return Err(InvariantError::Other(format!(
                "thickness sample at face {f} of a mesh of {} faces",
                self.face_count
            )));
        }
        if let Some(i) = self
            .diameter
            .iter()
            .position(|d| !(d.is_finite() && *d > 0.0))
        {
            return Err(InvariantError::Other(format!(
                "face {}: shape diameter {} must be finite and positive",
                self.faces[i], self.diameter[i]
            )));
        }
        Ok(())
    }

    /// Per face of the mesh: the natural log of its diameter, NaN where it was not measured.
    #[must_use]
    pub fn log_diameter_per_face(&self) -> Vec<f64> {
        let mut values = vec![f64::NAN; self.face_count as usize];
        for (&f, &d) in self.faces.iter().zip(&self.diameter) {
            values[f as usize] = d.ln();
        }
        values
    }
}
