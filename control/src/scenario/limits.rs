//! The bounds of a scenario's values (files, flags and events alike).

/// The largest torso-mass error a scenario may ask for (a 600 kg torso on RABBIT).
pub const MAX_TORSO_MASS_SCALE: f64 = 50.0;
