//! The interactive viewer (eframe + egui over the wgpu mode renderer):
//! sliders that re-solve on a solver thread while the mode keeps animating,
//! the mode table, the stability map and a μ sweep.
//!
//! Data flow: the panels (`panels/`) read a `Session` and return actions;
//! [`app::ViewerApp`] applies them, and the session submits the edited
//! scenario to the [`solver_thread::SolverThread`]s of [`live`] (solve, shape,
//! sweep); replies come back tagged with their request, and
//! [`view3d::ModeView`] draws the selected mode off-screen into a texture that
//! egui shows.
mod action;
pub mod app;
mod benchmark;
mod file_dialog;
pub mod live;
mod panels;
mod session;
pub mod solver_thread;
pub mod view3d;

pub use app::{ViewerApp, ViewerOptions};
pub use benchmark::Benchmark;

/// Opens the viewer window; returns when it is closed. Without a display it
/// fails at once with a pointer to the headless commands.
pub fn run(options: ViewerOptions) -> Result<(), String> {
    if cfg!(target_os = "linux")
        && std::env::var_os("DISPLAY").is_none()
        && std::env::var_os("WAYLAND_DISPLAY").is_none()
    {
        return Err(format!(
            "no display (DISPLAY and WAYLAND_DISPLAY are unset): the viewer needs a window. {HEADLESS}"
        ));
    }
    let native = eframe::NativeOptions {
        viewport: eframe::egui::ViewportBuilder::default().with_inner_size([1280.0, 800.0]).with_title("railmodes"),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    let mut failure = None;
    let result = eframe::run_native(
        "railmodes",
        native,
        Box::new(|cc| match ViewerApp::new(&cc.egui_ctx, cc.wgpu_render_state.as_ref(), options) {
            Ok(app) => Ok(Box::new(app) as Box<dyn eframe::App>),
            Err(e) => {
                failure = Some(e.clone());
                Err(e.into())
            }
        }),
    );
    match (failure, result) {
        (Some(e), _) => Err(e),
        (None, Err(e)) => Err(format!("cannot open the viewer window: {e}. {HEADLESS}")),
        (None, Ok(())) => Ok(()),
    }
}

/// Repaints the window from another thread (a solver reply, a dialog answer).
fn wake(ctx: &eframe::egui::Context) -> impl Fn() + Send + 'static {
    let ctx = ctx.clone();
    move || ctx.request_repaint()
}

/// The median of `values`, `None` if there are none: frame rates from frame
/// times.
fn median(values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// Where a user without a window goes instead.
const HEADLESS: &str = "Headless: `railmodes solve --scenario assets/curved-r300.toml` (table), \
    `railmodes export --scenario assets/curved-r300.toml --most-unstable --out frames` (PNG frames), \
    `railmodes --help` for the rest";
