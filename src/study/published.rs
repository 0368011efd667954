//! The paper's published results (section 3, Figs. 5–11), as the report and its plots mark them.

use super::plot::Published;

/// A published unstable mode.
const fn mode(frequency_hz: f64, zeta: f64) -> Published {
    Published::Mode { frequency_hz, zeta }
}

/// Paper Fig. 5: curved track, μ = 0.4, no damping.
pub const FIG5: [Published; 5] =
    [mode(315.36, -0.005), mode(381.28, -0.004), mode(431.84, -0.009), mode(477.57, -0.040), mode(798.79, -0.004)];
/// Paper Fig. 6: straight track, μ = 0.4.
pub const FIG6: [Published; 2] = [mode(431.50, -0.0007), mode(614.62, -0.0022)];
/// Paper Figs. 7–8: curved track, C_V = 14 500, C_L = 27 300 N s/m.
pub const FIG8: [Published; 2] = [mode(476.70, -0.026), mode(1157.4, -0.007)];
/// Paper Fig. 9: "always self-excited vibration of frequency at about 476.7 Hz" (ζ not given).
pub const FIG9: [Published; 1] = [Published::Frequency(476.7)];
/// Paper Fig. 10(a): μ = 0.21, one mode at ζ −0.00064; (b) μ = 0.8, five unstable modes, ζ down to −0.082 (f not given).
pub const FIG10A: [Published; 1] = [Published::Zeta(-0.00064)];
pub const FIG10B: [Published; 1] = [Published::Zeta(-0.082)];
/// Paper Fig. 11(c): k_V = 58.8e6, k_L = 29.4e6 N/m (ζ not given).
pub const FIG11C: [Published; 2] = [Published::Frequency(506.66), Published::Frequency(704.09)];
