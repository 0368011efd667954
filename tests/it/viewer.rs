//! The viewer, driven through egui_kittest (egui's own harness, which renders
//! off-screen with wgpu, lavapipe in CI) and, as a real binary, in a window
//! under Xvfb. The scenario is the curved one on a short coarse track, so a
//! solve takes seconds.
#![cfg(feature = "viewer")]

use std::process::Command;
use std::time::{Duration, Instant};

use eframe::egui::accesskit::Role;
use egui_kittest::kittest::Queryable;
use egui_kittest::{wgpu, Harness};
use railmodes::solver::scenario::RailBeam;
use railmodes::viewer::{ViewerApp, ViewerOptions};

const SMALL: [&str; 5] = [
    "track.rail_length=3.6",
    "analysis.cutoff_hz=1300",
    "mesh.wheel_circumferential_divisions=8",
    "mesh.wheel_element_size=0.06",
    "mesh.rail_element_length=0.1",
];

fn options() -> ViewerOptions {
    ViewerOptions {
        scenario_path: "assets/curved-r300.toml".into(),
        overrides: SMALL.iter().map(|s| s.to_string()).collect(),
        band: (20.0, 1200.0),
        zeta: -0.001,
        presentation: false,
        teaching: false,
        benchmark: None,
    }
}

/// The viewer in egui's harness, its 3D view on the harness's own device.
fn harness() -> Harness<'static, ViewerApp> {
    harness_with(options())
}

fn harness_with(options: ViewerOptions) -> Harness<'static, ViewerApp> {
    std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    let render_state = wgpu::create_render_state(wgpu::default_wgpu_setup(), Default::default());
    let app = ViewerApp::new(&Default::default(), Some(&render_state), options).expect("the viewer starts");
    Harness::builder()
        .with_size([1280.0, 800.0])
        .renderer(wgpu::WgpuTestRenderer::from_render_state(render_state))
        .build_ui_state(|ui, app: &mut ViewerApp| app.frame(ui), app)
}

/// Steps the UI until `done` holds (the solver threads work meanwhile).
fn step_until(harness: &mut Harness<'_, ViewerApp>, what: &str, done: impl Fn(&ViewerApp) -> bool) {
    let deadline = Instant::now() + Duration::from_secs(300);
    while !done(harness.state()) {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        harness.step();
        std::thread::sleep(Duration::from_millis(20));
    }
    harness.step();
}

#[test]
fn mu_slider_resolves_row_selection_changes_the_mode_and_a_failed_solve_keeps_the_table() {
    let mut h = harness();
    step_until(&mut h, "the first solution and its mode", |app| app.shown_mode().is_some() && !app.busy());
    let first = h.state().table();
    assert!(first.len() > 3, "modes in the band: {}", first.len());
    assert_eq!(h.state().solved_mu(), Some(0.4));

    // μ slider → a new solution at the new μ, with another table.
    h.get_by_role_and_label(Role::Slider, "friction μ").set_value_accesskit(0.6);
    step_until(&mut h, "the re-solve at μ = 0.6", |app| app.solved_mu() == Some(0.6) && !app.busy());
    let second = h.state().table();
    assert_ne!(first, second, "the table must change with μ");
    assert!(h.query_by_label_contains("μ 0.600").is_some(), "status names the solved μ");

    // Selecting a row → that mode is drawn, and the picture changes.
    let before = h.render().expect("render");
    let row = h.state().table()[2];
    h.get_by_label("3").click();
    step_until(&mut h, "the selected mode's shape", |app| app.shown_mode() == Some(row) && !app.busy());
    let after = h.render().expect("render");
    assert_eq!(before.dimensions(), after.dimensions());
    let changed = before.pixels().zip(after.pixels()).filter(|(a, b)| a != b).count();
    assert!(changed > 1000, "only {changed} pixels changed after selecting another mode");

    // A band above the mode cutoff: the solve fails, the status says so, the table stays.
    h.get_by_role_and_label(Role::SpinButton, "band max").set_value_accesskit(5000.0);
    step_until(&mut h, "the failed solve", |app| app.status_error().is_some() && !app.busy());
    let error = h.state().status_error().unwrap();
    assert!(error.contains("cutoff"), "{error}");
    assert!(h.query_by_label_contains("solve failed").is_some(), "the error is on screen");
    assert_eq!(h.state().table(), second, "the last good table stays");
}

/// The rails' beam theory is a choice in the parameters panel: choosing
/// Timoshenko rails re-solves with new normal modes, and the table changes.
#[test]
fn choosing_timoshenko_rails_resolves_with_new_normal_modes() {
    let mut h = harness();
    step_until(&mut h, "the first solution", |app| app.solved_rail_beam().is_some() && !app.busy());
    assert_eq!(h.state().solved_rail_beam(), Some(RailBeam::Vlasov), "the shipped scenarios use Vlasov rails");
    let first = h.state().table();
    h.get_by_label("Timoshenko rails").click();
    step_until(&mut h, "the re-solve with Timoshenko rails", |app| {
        app.solved_rail_beam() == Some(RailBeam::Timoshenko) && !app.busy()
    });
    assert_ne!(h.state().table(), first, "the table must change with the rails' torsion");
}

/// The teaching preset: one click hides the side panels and shows the
/// 2-DOF model with its own μ slider, which re-solves the full model too.
#[test]
fn teaching_preset_shows_the_two_dof_model_and_its_slider_moves_the_full_model() {
    let mut h = harness();
    step_until(&mut h, "the first solution", |app| app.solved_mu().is_some() && !app.busy());
    assert!(h.query_by_role_and_label(Role::Slider, "friction μ (both models)").is_none());
    h.get_by_label("Teaching preset").click();
    h.run_steps(2);
    assert!(h.query_by_role_and_label(Role::Slider, "friction μ").is_none(), "presentation mode hides the parameters");
    assert!(h.query_all_by_label_contains("μ_c = 0.456").next().is_some(), "the 2-DOF threshold is shown");
    h.get_by_role_and_label(Role::Slider, "friction μ (both models)").set_value_accesskit(0.3);
    step_until(&mut h, "the re-solve at μ = 0.3", |app| app.solved_mu() == Some(0.3) && !app.busy());
}

/// A scenario whose size estimate is refused (the reviewer's 1e9 m rail,
/// which aborted the process in an allocation): the viewer solves nothing,
/// says why with the estimate, and offers to force it; the window lives on.
#[test]
fn an_oversized_scenario_is_not_solved_until_forced() {
    let mut options = options();
    options.overrides.push("track.rail_length=1e9".into());
    let mut h = harness_with(options);
    h.run_steps(3);
    assert!(!h.state().busy(), "nothing may be solving");
    assert!(h.state().table().is_empty());
    assert!(h.query_by_label_contains("not solved: the model would").is_some(), "the refusal is on screen");
    assert!(h.query_by_label_contains("lower track.rail_length").is_some(), "it names the key");
    assert!(h.query_by_label_contains("--force").is_none(), "the viewer's remedy is its button, not a flag");
    assert!(h.query_by_label("solve anyway").is_some(), "the viewer offers to force it");
}

fn railmodes() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_railmodes"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

#[test]
fn without_a_display_the_viewer_says_so_and_points_to_the_headless_commands() {
    let out = railmodes().env_remove("DISPLAY").env_remove("WAYLAND_DISPLAY").output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("no display") && stderr.contains("railmodes solve"), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
}

/// The real binary in an X window (Xvfb, software Vulkan): it solves, shows
/// the mode, re-solves after a μ change, takes a screenshot after 30 frames
/// and closes itself. The screenshot must not be blank.
#[test]
fn real_binary_under_xvfb_draws_the_mode_and_closes() {
    let shot = std::env::temp_dir().join(format!("railmodes-viewer-{}.png", std::process::id()));
    let mut args: Vec<String> = ["-a", "-s", "-screen 0 1280x800x24"].map(String::from).to_vec();
    args.push(env!("CARGO_BIN_EXE_railmodes").into());
    args.extend(["view", "--benchmark", shot.to_str().unwrap(), "--benchmark-frames", "30"].map(String::from));
    for s in SMALL {
        args.extend(["--set".to_string(), s.to_string()]);
    }
    let out = Command::new("xvfb-run")
        .args(&args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .env("WGPU_BACKEND", "vulkan")
        .output()
        .expect("xvfb-run (Debian package xvfb) must be installed; .ci/run installs it");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "exit {:?}\n{stdout}\n{}", out.status, String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("viewer benchmark:"), "{stdout}");
    println!("{stdout}");
    let image = image::open(&shot).expect("screenshot written").to_rgba8();
    let first = *image.get_pixel(0, 0);
    let distinct = image.pixels().filter(|p| **p != first).count();
    assert!(
        distinct > (image.width() * image.height() / 10) as usize,
        "screenshot looks blank: {distinct} pixels differ"
    );
    std::fs::remove_file(&shot).ok();
}
