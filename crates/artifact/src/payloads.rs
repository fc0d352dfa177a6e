//! The stage outputs the mesh model defines, as artifact sections: each kind and its check.

use morphoseg_mesh::InvariantError;
use morphoseg_mesh::descriptors::Descriptors;
use morphoseg_mesh::graph::DualGraph;
use morphoseg_mesh::thickness::Thickness;
use morphoseg_mesh::tree::Hierarchy;

use crate::{Artifact, ArtifactKind};

macro_rules! validated_by_the_model {
    ($($ty:ty => $kind:ident),* $(,)?) => {
        $(
            impl Artifact for $ty {
                const KIND: ArtifactKind = ArtifactKind::$kind;

                fn validate(&self) -> Result<(), InvariantError> {
                    <$ty>::validate(self)
                }
            }
        )*
    };
}

validated_by_the_model! {
    DualGraph => Graph,
    Hierarchy => Hierarchy,
    Thickness => Thickness,
    Descriptors => Descriptors,
}
