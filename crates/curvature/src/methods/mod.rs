//! One module per curvature estimator; each exposes `curvature(&Mesh, …) -> CurvatureField`.

pub mod quadric;
pub mod rusinkiewicz;
