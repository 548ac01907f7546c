//! The codes by which the shaders read the host's enums: one function per
//! enum, each an exhaustive match, so that a new variant does not compile
//! until the device has its code (`shaders/common.wgsl` and `step.wgsl`
//! read them).

use talus_sim::contact::Catch;
use talus_solver::friction_law::FrictionLaw;
use talus_solver::kernel::KernelKind;
use talus_solver::material::DpFit;

/// A kernel as `kernel_w` and `kernel_dw` of `shaders/common.wgsl` read it.
pub(crate) fn kernel_code(kind: KernelKind) -> u32 {
    match kind {
        KernelKind::YangLiu => 0,
        KernelKind::WendlandC2 => 1,
        KernelKind::CubicSpline => 2,
    }
}

/// A basal law as the shader reads it: its code and parameters
/// (`effective_mu` and `slide` of `shaders/step.wgsl`). Every law must have
/// its arm here: a new law does not compile until the device has it.
pub(crate) fn law_code(law: Option<FrictionLaw>) -> (u32, [f64; 4]) {
    match law {
        None => (0, [0.0; 4]),
        Some(FrictionLaw::Coulomb { mu, .. }) => (1, [mu, 0.0, 0.0, 0.0]),
        Some(FrictionLaw::Lucas2014 {
            mu_0, mu_w, u_w, ..
        }) => (2, [mu_0, mu_w, u_w, 0.0]),
        Some(FrictionLaw::Wang2017 { .. }) => (3, [0.0; 4]),
        Some(FrictionLaw::Voellmy {
            mu, xi, min_shear, ..
        }) => (4, [mu, xi, min_shear, 0.0]),
    }
}

/// How a tank wall catches a particle, as the shader reads it.
pub(crate) fn catch_code(catch: Catch) -> u32 {
    match catch {
        Catch::Slip => 0,
        Catch::Friction(_) => 1,
        Catch::Stick => 2,
    }
}

/// How the cone is fitted, as the shader's `cone` reads it.
pub(crate) fn fit_code(fit: DpFit) -> f64 {
    match fit {
        DpFit::PlaneStrain => 0.0,
        DpFit::PlaneStrainNonAssociated => 1.0,
        DpFit::CompressionCone => 2.0,
    }
}
