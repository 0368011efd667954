//! Off-screen rendering of complex mode shapes (lavapipe in CI): content,
//! phase, determinism against a golden image, the pixel a displaced vertex
//! lands on, export, and the error without a GPU.
//!
//! Most modes here are synthetic, analytic fields with consistent beam
//! rotations (known pixels to check against); one test draws the solver's
//! most unstable mode. Images are written under the target directory's test
//! tmpdir for inspection.

use std::f64::consts::{FRAC_PI_2, TAU};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use faer::c64;
use glam::{DVec3, Vec2, Vec3};
use image::RgbaImage;
use railmodes::export::frames::{write_frames, FramesError};
use railmodes::render::frame::OFFSCREEN_FORMAT;
use railmodes::render::primitives::{Layer, SurfaceKind};
use railmodes::render::surface::{SceneGeometry, SpringDirection};
use railmodes::render::{ColourBy, FrameSettings, Gpu, ModeScene, RenderError, Renderer, View, ViewPreset};
use railmodes::solver::model::track::RailLayout;
use railmodes::solver::model::{Model, Part};
use railmodes::solver::scenario::Scenario;

/// Set when this binary runs itself as the child of the no-adapter test.
const NO_ADAPTER_CHILD: &str = "RAILMODES_TEST_NO_ADAPTER_CHILD";

struct Fixture {
    model: Model,
    geometry: SceneGeometry,
}

/// The curved scenario's model and scene geometry, built once per test binary.
fn fixture() -> &'static Fixture {
    static FIXTURE: OnceLock<Fixture> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        // lavapipe warns without a runtime directory; give it a private one
        // before any thread opens a device.
        let runtime = std::env::temp_dir().join(format!("railmodes-xdg-{}", std::process::id()));
        std::fs::create_dir_all(&runtime).unwrap();
        std::env::set_var("XDG_RUNTIME_DIR", &runtime);
        let scenario = Scenario::from_toml_str(
            include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/curved-r300.toml")),
            "curved",
            &[],
        )
        .unwrap();
        let model = Model::build(&scenario).unwrap();
        let started = std::time::Instant::now();
        let geometry = SceneGeometry::new(&model);
        println!(
            "scene: {} vertices, {} triangles, {} ghost lines, built in {:.2} s",
            geometry.vertices.len(),
            geometry.triangles.len() / 3,
            geometry.edges.len() / 2,
            started.elapsed().as_secs_f64()
        );
        Fixture { model, geometry }
    })
}

fn scene_with(mode: Option<&[c64]>) -> ModeScene {
    let mut scene = ModeScene::new(fixture().geometry.clone());
    if let Some(shape) = mode {
        scene.set_mode(shape).unwrap();
    }
    scene
}

fn renderer() -> Renderer {
    fixture();
    let renderer = Renderer::headless().unwrap();
    println!("adapter: {}", renderer.gpu().describe());
    renderer
}

fn output_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("render");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A travelling-wave complex mode: on each wheel an axial (out-of-plane)
/// wave with two nodal diameters, Re ∝ cos 2φ, Im ∝ sin 2φ (so it turns
/// with θ); on each rail a vertical and lateral bending wave of 1.2 m
/// wavelength decaying from the contact, Re ∝ cos kx, Im ∝ sin kx, with
/// the rotations equal to the slopes (ry = −∂uz/∂x, rz = ∂uy/∂x).
fn travelling_wave(model: &Model) -> Vec<c64> {
    let mut shape = vec![c64::new(0.0, 0.0); model.ndof];
    let radius = model.contacts[0].point.z.abs();
    let (k, decay) = (TAU / 1.2, 3.0);
    for (node, &p) in model.positions.iter().enumerate() {
        let d = model.first_dof[node];
        match model.part[node] {
            Part::Wheelset => {
                let phi = p.x.atan2(-p.z);
                let r2 = (p.x * p.x + p.z * p.z) / (radius * radius);
                shape[d + 1] = c64::new(r2 * (2.0 * phi).cos(), r2 * (2.0 * phi).sin());
            }
            Part::HighRail | Part::LowRail => {
                let x = p.x;
                let e = (-x.abs() / decay).exp();
                let de = -x.signum() / decay * e;
                let wave = c64::new(e * (k * x).cos(), e * (k * x).sin());
                let slope =
                    c64::new(de * (k * x).cos() - e * k * (k * x).sin(), de * (k * x).sin() + e * k * (k * x).cos());
                shape[d + 1] = 0.5 * wave;
                shape[d + 2] = wave;
                shape[d + 4] = -slope;
                shape[d + 5] = 0.5 * slope;
            }
        }
    }
    shape
}

fn background(settings: &FrameSettings) -> [u8; 3] {
    // The clear colour as an sRGB target stores it (sRGB bytes of the setting).
    settings.background.map(|c| (c * 255.0).round() as u8)
}

fn is_background(pixel: &image::Rgba<u8>, bg: [u8; 3]) -> bool {
    (0..3).all(|c| (pixel[c] as i32 - bg[c] as i32).abs() <= 2)
}

fn differing_fraction(a: &RgbaImage, b: &RgbaImage, threshold: i32) -> f64 {
    let differing = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| (0..3).any(|c| (p[c] as i32 - q[c] as i32).abs() > threshold))
        .count();
    differing as f64 / (a.width() * a.height()) as f64
}

/// Close-up of the high-rail contact: the frame is not blank, and the
/// wheel is where the camera's own projection puts it (upper part of the
/// frame, contact in the lower middle): nearly every projected wheel
/// vertex inside the frame lands on a drawn, non-background pixel.
#[test]
fn close_up_shows_the_wheel_where_projected() {
    let shape = travelling_wave(&fixture().model);
    let scene = scene_with(Some(&shape));
    let mut renderer = renderer();
    let settings =
        FrameSettings { view: View::Preset(ViewPreset::ContactLeft), width: 640, height: 360, ..Default::default() };
    let image = renderer.render(&scene, &settings).unwrap();
    image.save(output_dir().join("contact_left.png")).unwrap();
    let bg = background(&settings);
    let drawn = image.pixels().filter(|p| !is_background(p, bg)).count() as f64 / (640.0 * 360.0);
    println!("contact-left: {:.1} % of pixels drawn", 100.0 * drawn);
    assert!(drawn > 0.3, "close-up nearly blank: {drawn}");

    let camera = settings.camera(&scene);
    let scale = settings.displacement_scale(&scene);
    let geometry = scene.geometry();
    let wheel_vertices = (0..geometry.vertices.len()).filter(|&i| {
        let p = geometry.position(i);
        geometry.vertices[i].surface == SurfaceKind::Modal as u32 && p.y > 0.3 && p.z > -0.45
    });
    let (mut inside, mut on_drawn, mut sum) = (0, 0, Vec2::ZERO);
    for i in wheel_vertices {
        let Some(px) = camera.project(scene.displaced_position(i, settings.theta, scale), 640, 360) else { continue };
        if px.x < 0.0 || px.y < 0.0 || px.x >= 640.0 || px.y >= 360.0 {
            continue;
        }
        inside += 1;
        sum += px;
        if !is_background(image.get_pixel(px.x as u32, px.y as u32), bg) {
            on_drawn += 1;
        }
    }
    let centroid = sum / inside as f32;
    let contact = camera.project(scene.landmarks().contacts[0].as_vec3(), 640, 360).unwrap();
    println!("wheel vertices in frame: {inside}, on drawn pixels: {on_drawn}; centroid {centroid}, contact {contact}");
    assert!(inside > 1000);
    assert!(on_drawn as f64 >= 0.99 * inside as f64, "{on_drawn} of {inside} wheel vertices on drawn pixels");
    assert!(centroid.y < 180.0, "wheel centroid {centroid} should be in the upper half");
    assert!((contact.x - 320.0).abs() < 64.0 && contact.y > 180.0, "contact at {contact}");
}

/// Geometry alone (plain colour): θ = 0 and θ = π/2 of the travelling wave
/// differ, and both differ from the undeformed shape.
#[test]
fn phase_changes_the_frame() {
    let shape = travelling_wave(&fixture().model);
    let scene = scene_with(Some(&shape));
    let undeformed = scene_with(None);
    let mut renderer = renderer();
    let settings = FrameSettings {
        width: 480,
        height: 270,
        colour: ColourBy::Plain,
        ghost: false,
        scale_factor: 2.0,
        ..Default::default()
    };
    let at_zero = renderer.render(&scene, &settings).unwrap();
    let at_quarter = renderer.render(&scene, &FrameSettings { theta: FRAC_PI_2, ..settings.clone() }).unwrap();
    let rest = renderer.render(&undeformed, &settings).unwrap();
    let (phase, shape_0, shape_q) = (
        differing_fraction(&at_zero, &at_quarter, 8),
        differing_fraction(&at_zero, &rest, 8),
        differing_fraction(&at_quarter, &rest, 8),
    );
    println!("pixels differing: θ 0 vs π/2 {phase:.4}, θ 0 vs undeformed {shape_0:.4}, π/2 vs undeformed {shape_q:.4}");
    for (name, f) in [("θ = 0 vs π/2", phase), ("θ = 0 vs undeformed", shape_0), ("θ = π/2 vs undeformed", shape_q)]
    {
        assert!(f > 0.01, "{name}: only {f} of the pixels differ");
    }
}

const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/wheelset_320x180.png");

/// The same frame twice is bit-identical, and matches the checked-in
/// golden image (lavapipe) within a small tolerance: mean channel
/// difference under 1/255 and under 0.5 % of pixels off by more than 24.
/// RAILMODES_BLESS=1 rewrites the golden image. On failure the frame and
/// a difference image are written next to the other test images.
#[test]
fn frame_is_deterministic_and_matches_golden() {
    let shape = travelling_wave(&fixture().model);
    let scene = scene_with(Some(&shape));
    let mut renderer = renderer();
    let settings = FrameSettings { theta: 0.7, width: 320, height: 180, ..Default::default() };
    let first = renderer.render(&scene, &settings).unwrap();
    let second = renderer.render(&scene, &settings).unwrap();
    assert!(first.as_raw() == second.as_raw(), "two renders of one frame differ");

    if std::env::var_os("RAILMODES_BLESS").is_some() {
        first.save(GOLDEN).unwrap();
        println!("golden image rewritten: {GOLDEN}");
        return;
    }
    let golden = image::open(GOLDEN).expect("golden image (RAILMODES_BLESS=1 writes it)").to_rgba8();
    assert_eq!(golden.dimensions(), first.dimensions());
    let mut diff = RgbaImage::new(320, 180);
    let (mut total, mut large) = (0u64, 0usize);
    for ((p, q), d) in first.pixels().zip(golden.pixels()).zip(diff.pixels_mut()) {
        let delta: [u8; 3] = std::array::from_fn(|c| (p[c] as i32 - q[c] as i32).unsigned_abs() as u8);
        total += delta.iter().map(|&v| v as u64).sum::<u64>();
        large += usize::from(delta.iter().any(|&v| v > 24));
        *d = image::Rgba([delta[0].saturating_mul(4), delta[1].saturating_mul(4), delta[2].saturating_mul(4), 255]);
    }
    let mean = total as f64 / (3.0 * 320.0 * 180.0);
    let large_fraction = large as f64 / (320.0 * 180.0);
    println!("golden: mean channel difference {mean:.4}, pixels off by > 24: {:.3} %", 100.0 * large_fraction);
    if mean >= 1.0 || large_fraction >= 0.005 {
        let (actual, diff_path) = (output_dir().join("golden_actual.png"), output_dir().join("golden_diff.png"));
        first.save(&actual).unwrap();
        diff.save(&diff_path).unwrap();
        panic!(
            "frame differs from {GOLDEN}: mean {mean:.3}, {:.2} % large; wrote {} and {}",
            100.0 * large_fraction,
            actual.display(),
            diff_path.display()
        );
    }
}

/// Pixel round trip. A rigid translation of every node by (0.6, 0, 0.8) per
/// unit of φ (beam rotations zero) moves each drawn vertex by exactly
/// s (0.6, 0, 0.8) — shape functions sum to one. Seen from the side on a
/// black background, the top edge of the drawn wheelset in the column of
/// its topmost vertex must be where the CPU projection (same camera
/// matrices, same displacement scale) puts that displaced vertex, within
/// a pixel; the undisplaced vertex projects well away from it.
#[test]
fn displaced_vertex_lands_on_its_projected_pixel() {
    let model = &fixture().model;
    let direction = DVec3::new(0.6, 0.0, 0.8);
    let mut shape = vec![c64::new(0.0, 0.0); model.ndof];
    for &d in &model.first_dof {
        for (k, component) in direction.to_array().into_iter().enumerate() {
            shape[d + k] = c64::new(component, 0.0);
        }
    }
    let scene = scene_with(Some(&shape));
    let mut renderer = renderer();
    let (width, height) = (960, 540);
    let settings = FrameSettings {
        view: View::Preset(ViewPreset::Side),
        width,
        height,
        scale_factor: 2.0,
        colour: ColourBy::Plain,
        ghost: false,
        colour_bar: false,
        background: [0.0, 0.0, 0.0],
        ..Default::default()
    };
    let image = renderer.render(&scene, &settings).unwrap();
    image.save(output_dir().join("round_trip_side.png")).unwrap();

    let camera = settings.camera(&scene);
    let scale = settings.displacement_scale(&scene);
    let geometry = scene.geometry();
    let project = |p: Vec3| camera.project(p, width, height).unwrap();
    let wheelset = (0..geometry.vertices.len()).filter(|&i| geometry.vertices[i].surface == SurfaceKind::Modal as u32);
    let top = wheelset
        .map(|i| (i, project(scene.displaced_position(i, 0.0, scale))))
        .min_by(|a, b| a.1.y.total_cmp(&b.1.y))
        .unwrap();
    let (vertex, expected) = top;
    let moved = scene.displaced_position(vertex, 0.0, scale) - geometry.position(vertex);
    assert!((moved - (scale * direction).as_vec3()).length() < 1e-6, "moved by {moved}");
    let rest = project(geometry.position(vertex));

    let column = expected.x.floor() as u32;
    let first_row = (0..height).find(|&y| image.get_pixel(column, y).0[..3].iter().any(|&c| c > 40)).unwrap();
    let found = first_row as f32 + 0.5;
    println!(
        "displacement {:.1} mm; top vertex {vertex} at {:.4}: projected displaced {expected}, undisplaced {rest}; \
         first drawn row in column {column}: {first_row} (error {:.2} px)",
        1e3 * scale,
        geometry.position(vertex),
        found - expected.y
    );
    assert!((rest - expected).length() > 8.0, "the test displacement must move the vertex visibly");
    assert!((found - expected.y).abs() < 1.0, "top edge at row {first_row}, expected y = {}", expected.y);
}

/// With no Vulkan driver (VK_ICD_FILENAMES to a missing file, Vulkan only),
/// asking for the renderer is a clear NoAdapter error that names the
/// package to install, not a panic. Runs in a child process so the
/// environment change stays there.
#[test]
fn no_adapter_is_a_clear_error() {
    let exe = std::env::current_exe().unwrap();
    let out = std::process::Command::new(exe)
        .args(["render::no_adapter_child", "--exact", "--nocapture", "--test-threads=1"])
        .env(NO_ADAPTER_CHILD, "1")
        .env("VK_ICD_FILENAMES", "/nonexistent/railmodes-missing-icd.json")
        .env("WGPU_BACKEND", "vulkan")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    println!("{text}");
    assert!(out.status.success(), "child failed");
    assert!(text.contains("child saw: no GPU adapter found"), "{text}");
    assert!(text.contains("mesa-vulkan-drivers"));
}

/// The child half of `no_adapter_is_a_clear_error` (passes trivially when run directly).
#[test]
fn no_adapter_child() {
    if std::env::var_os(NO_ADAPTER_CHILD).is_none() {
        return;
    }
    match Renderer::headless() {
        Err(e @ RenderError::NoAdapter(_)) => println!("child saw: {e}"),
        Err(e) => panic!("expected NoAdapter, got {e}"),
        Ok(r) => panic!("an adapter was found without a driver: {}", r.gpu().describe()),
    }
}

/// Export: a cycle of 8 frames and a GIF land complete under their names,
/// frame k at θ = 2πk/8. A destination that is not empty, or one in a
/// missing directory, is an error that leaves no files behind. Prints the
/// per-frame time (render + readback + PNG) at 1280 × 720.
#[test]
fn export_writes_a_cycle_atomically() {
    let shape = travelling_wave(&fixture().model);
    let scene = scene_with(Some(&shape));
    let mut renderer = renderer();
    let root = output_dir().join("export");
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let settings = FrameSettings { view: View::Preset(ViewPreset::ContactRight), ..Default::default() };
    let frames_dir = root.join("frames");
    let gif = root.join("cycle.gif");
    let report = write_frames(&mut renderer, &scene, &settings, 8, &frames_dir, Some(&gif)).unwrap();
    print_export_speed("4× MSAA, with GIF", &report);
    assert_eq!(report.files.len(), 8);
    // The pipelined export writes exactly the frames of sequential renders.
    for (k, file) in report.files.iter().enumerate() {
        assert_eq!(file, &frames_dir.join(format!("frame_{k:04}.png")));
        let written = image::open(file).unwrap().to_rgba8();
        let direct =
            renderer.render(&scene, &FrameSettings { theta: TAU * k as f64 / 8.0, ..settings.clone() }).unwrap();
        assert!(written.as_raw() == direct.as_raw(), "frame {k} differs from a direct render at its phase");
    }
    let second = image::open(&report.files[2]).unwrap().to_rgba8();
    let gif_frames = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(std::fs::File::open(&gif).unwrap()))
        .map(|d| image::AnimationDecoder::into_frames(d).count())
        .unwrap();
    assert_eq!(gif_frames, 8);

    let listing = || {
        let mut names: Vec<String> =
            std::fs::read_dir(&root).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        names
    };
    let before = listing();
    let again = write_frames(&mut renderer, &scene, &settings, 2, &frames_dir, Some(&root.join("other.gif")));
    assert!(again.is_err(), "exporting into a non-empty directory must fail");
    println!("{}", again.unwrap_err());
    let missing = write_frames(&mut renderer, &scene, &settings, 2, &root.join("no/such/dir"), None);
    println!("{}", missing.as_ref().unwrap_err());
    assert!(matches!(missing, Err(FramesError::Output(_))));
    // A failure mid-cycle, with frames already written and one waiting for
    // the writer: the growth e^{200 θ} overflows from frame 5 of 8 on (the
    // tiny scale factor keeps the frames before it drawable).
    let overflowing = FrameSettings { growth_per_radian: 200.0, scale_factor: 1e-300, ..settings.clone() };
    let failed =
        write_frames(&mut renderer, &scene, &overflowing, 8, &root.join("overflow"), Some(&root.join("o.gif")));
    println!("{}", failed.as_ref().unwrap_err());
    assert!(matches!(failed, Err(FramesError::Render(RenderError::Settings(_)))));
    assert_eq!(listing(), before, "failed exports left files behind");

    // Without MSAA: the same frames less edge smoothing, and faster on a software device.
    let mut single = Renderer::new(Gpu::headless().unwrap(), OFFSCREEN_FORMAT, 1).unwrap();
    let plain_dir = root.join("single-sample");
    let report = write_frames(&mut single, &scene, &settings, 8, &plain_dir, None).unwrap();
    print_export_speed("1× (no MSAA)", &report);
    let aliased = image::open(&report.files[2]).unwrap().to_rgba8();
    let edges = differing_fraction(&aliased, &second, 24);
    println!("1× vs 4× MSAA: {:.2} % of pixels differ by more than 24", 100.0 * edges);
    assert!(edges < 0.05, "{edges}");
    assert!(matches!(Renderer::new(Gpu::headless().unwrap(), OFFSCREEN_FORMAT, 2), Err(RenderError::Settings(_))));
}

fn print_export_speed(what: &str, report: &railmodes::export::frames::ExportReport) {
    let stages = &report.stages;
    println!(
        "1280×720, {what}: {:.1} ms per frame (wall), {:.1} fps; stages: render + readback {:.1} ms, \
         PNG encode {:.1} ms, write {:.1} ms; GIF {:.2} s",
        1e3 * report.per_frame_seconds,
        1.0 / report.per_frame_seconds,
        1e3 * stages.render,
        1e3 * stages.png_encode,
        1e3 * stages.write,
        report.gif_seconds
    );
}

/// The overlay (a caption panel) is copied pixel for pixel into the
/// frame's top-left corner, 16 px in: opaque pixels land unchanged (within
/// the 8-bit sRGB round trip), transparent ones leave the frame as drawn
/// without an overlay.
#[test]
fn overlay_is_drawn_pixel_for_pixel() {
    let scene = scene_with(None);
    let mut renderer = renderer();
    let panel = RgbaImage::from_fn(40, 20, |x, y| {
        let alpha = if x < 30 { 255 } else { 0 };
        image::Rgba([(6 * x) as u8, (12 * y) as u8, 200, alpha])
    });
    let settings = FrameSettings { width: 200, height: 120, ..Default::default() };
    let plain = renderer.render(&scene, &settings).unwrap();
    let with_panel = renderer
        .render(&scene, &FrameSettings { overlay: Some(std::sync::Arc::new(panel.clone())), ..settings })
        .unwrap();
    let mut worst = 0;
    for (x, y, p) in panel.enumerate_pixels() {
        let drawn = with_panel.get_pixel(16 + x, 16 + y);
        let expected = if p[3] == 255 { p } else { plain.get_pixel(16 + x, 16 + y) };
        let error = (0..3).map(|c| (drawn[c] as i32 - expected[c] as i32).abs()).max().unwrap();
        worst = worst.max(error);
    }
    println!("overlay: largest channel error {worst}");
    assert!(worst <= 1, "overlay pixels off by {worst}");
    let outside = differing_fraction(&plain, &with_panel, 0);
    assert!((outside - 30.0 * 20.0 / (200.0 * 120.0)).abs() < 1e-9, "only the opaque panel pixels change: {outside}");
}

/// Every preset view renders; the frames are saved for a person to look at.
#[test]
fn preset_views_render() {
    let shape = travelling_wave(&fixture().model);
    let scene = scene_with(Some(&shape));
    let mut renderer = renderer();
    let bg = background(&FrameSettings::default());
    for preset in ViewPreset::ALL {
        let settings =
            FrameSettings { view: View::Preset(preset), width: 960, height: 540, theta: 0.5, ..Default::default() };
        let image = renderer.render(&scene, &settings).unwrap();
        let path = output_dir().join(format!("view_{}.png", preset.name()));
        image.save(&path).unwrap();
        let drawn = image.pixels().filter(|p| !is_background(p, bg)).count() as f64 / (960.0 * 540.0);
        println!("{}: {:.1} % drawn, {}", preset.name(), 100.0 * drawn, path.display());
        assert!(drawn > 0.05, "{}: nearly blank", preset.name());
    }
    // The close-ups undeformed in plain steel, to judge the geometry; the
    // contact points themselves are in frame.
    let undeformed = scene_with(None);
    for (preset, contact) in [(ViewPreset::ContactLeft, 0), (ViewPreset::ContactRight, 1)] {
        let settings = FrameSettings {
            view: View::Preset(preset),
            width: 960,
            height: 540,
            colour: ColourBy::Plain,
            ..Default::default()
        };
        renderer
            .render(&undeformed, &settings)
            .unwrap()
            .save(output_dir().join(format!("plain_{}.png", preset.name())))
            .unwrap();
        let camera = View::Preset(preset).camera(scene.landmarks(), 960.0 / 540.0);
        let p: DVec3 = scene.landmarks().contacts[contact];
        let px = camera.project(p.as_vec3(), 960, 540).unwrap();
        assert!(px.x > 0.0 && px.x < 960.0 && px.y > 0.0 && px.y < 540.0, "{}: contact at {px}", preset.name());
    }
}

/// The solver's own output, not a synthetic field: the most unstable
/// complex mode of the curved case (μ 0.4, 449.8 Hz) in the low-rail
/// close-up. The frame is not blank, the low-rail contact projects into the
/// frame onto a drawn pixel, and the frames at θ = 0, θ = π/2 and the
/// undeformed one differ (geometry only, plain colour).
#[test]
fn most_unstable_solver_mode_renders_and_moves() {
    use railmodes::solver::analysis::band::Band;
    use railmodes::solver::analysis::stability::SolveParameters;
    use railmodes::solver::analysis::{Analysis, Shapes};
    let scenario = fixture().model.scenario.clone();
    let analysis = Analysis::run(&scenario).unwrap();
    let parameters = SolveParameters::from_scenario(&scenario);
    let solution = analysis.solve(&parameters, Band::PAPER, Shapes::Unstable(-0.001)).unwrap();
    let worst = solution.eigenvalues[0];
    assert!(worst.damping_ratio < -0.001, "the curved case should have an unstable mode: {worst:?}");
    let mode = &solution.modes[0];
    assert_eq!(mode.eigenvalue, worst);
    assert_eq!(analysis.model.ndof, fixture().model.ndof);

    let scene = scene_with(Some(&mode.shape));
    let undeformed = scene_with(None);
    let mut renderer = renderer();
    let settings = FrameSettings {
        view: View::Preset(ViewPreset::ContactRight),
        width: 480,
        height: 270,
        colour: ColourBy::Plain,
        ghost: false,
        ..Default::default()
    };
    let at_zero = renderer.render(&scene, &settings).unwrap();
    at_zero.save(output_dir().join("solver_mode_contact_right.png")).unwrap();
    let at_quarter = renderer.render(&scene, &FrameSettings { theta: FRAC_PI_2, ..settings.clone() }).unwrap();
    let rest = renderer.render(&undeformed, &settings).unwrap();

    let bg = background(&settings);
    let drawn = at_zero.pixels().filter(|p| !is_background(p, bg)).count() as f64 / (480.0 * 270.0);
    assert!(drawn > 0.3, "close-up nearly blank: {drawn}");
    let contact = settings.camera(&scene).project(scene.landmarks().contacts[1].as_vec3(), 480, 270).unwrap();
    assert!(contact.x > 0.0 && contact.x < 480.0 && contact.y > 0.0 && contact.y < 270.0, "contact at {contact}");
    assert!(!is_background(at_zero.get_pixel(contact.x as u32, contact.y as u32), bg));
    let (phase, moved) = (differing_fraction(&at_zero, &at_quarter, 8), differing_fraction(&at_zero, &rest, 8));
    println!(
        "{:.2} Hz, zeta {:.4}: {:.1} % drawn; pixels differing θ 0 vs π/2 {phase:.4}, vs undeformed {moved:.4}",
        worst.frequency_hz,
        worst.damping_ratio,
        100.0 * drawn
    );
    assert!(phase > 0.005 && moved > 0.005, "the mode barely moves the frame: {phase}, {moved}");
}

/// The spring glyphs' red-orange, which neither the colour map nor the
/// grey sleepers, steel and ground take.
fn is_spring_colour(pixel: &image::Rgba<u8>) -> bool {
    let [r, g, b, _] = pixel.0.map(i32::from);
    r > g + 30 && r > b + 30
}

/// Spring glyphs appear only when asked for, where the camera projects
/// them: in the high-rail close-up and the track view (plain colour, so
/// only the springs are red-orange), springs off leaves no spring-coloured
/// pixel; springs on gives many, every one of them inside the projected
/// box of some glyph's vertices (3 px margin), and the box of a coil at a
/// sleeper next to the wheelset holds some.
#[test]
fn spring_glyphs_are_drawn_only_when_shown() {
    let scene = scene_with(None);
    let geometry = scene.geometry();
    let glyph_vertices: usize = geometry.springs.iter().map(|g| g.vertices.len()).sum();
    println!(
        "{} spring glyphs, {glyph_vertices} vertices ({:.0} % of the scene's {})",
        geometry.springs.len(),
        100.0 * glyph_vertices as f64 / geometry.vertices.len() as f64,
        geometry.vertices.len()
    );
    let supports = RailLayout::new(&fixture().model.scenario).supports.len();
    assert_eq!(geometry.springs.len(), 2 * supports * 3, "two vertical and one lateral coil per rail and sleeper");
    let mut renderer = renderer();
    let (width, height) = (640, 360);
    for preset in [ViewPreset::ContactLeft, ViewPreset::Track] {
        let settings =
            FrameSettings { view: View::Preset(preset), width, height, colour: ColourBy::Plain, ..Default::default() };
        let off = renderer.render(&scene, &settings).unwrap();
        let on = renderer.render(&scene, &FrameSettings { show_springs: true, ..settings.clone() }).unwrap();
        on.save(output_dir().join(format!("springs_{}.png", preset.name()))).unwrap();
        let camera = settings.camera(&scene);
        let boxes: Vec<(Vec2, Vec2)> = geometry
            .springs
            .iter()
            .filter_map(|glyph| {
                let pixels: Option<Vec<Vec2>> = glyph
                    .vertices
                    .clone()
                    .map(|i| camera.project(geometry.position(i as usize), width, height))
                    .collect();
                let pixels = pixels?;
                let low = pixels.iter().fold(Vec2::INFINITY, |a, p| a.min(*p)) - 3.0;
                let high = pixels.iter().fold(Vec2::NEG_INFINITY, |a, p| a.max(*p)) + 3.0;
                Some((low, high))
            })
            .collect();
        let inside = |x: u32, y: u32| {
            let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            boxes.iter().any(|(lo, hi)| p.cmpge(*lo).all() && p.cmple(*hi).all())
        };
        let red_off = off.pixels().filter(|p| is_spring_colour(p)).count();
        let red_on: Vec<(u32, u32)> =
            on.enumerate_pixels().filter(|(_, _, p)| is_spring_colour(p)).map(|(x, y, _)| (x, y)).collect();
        let stray = red_on.iter().filter(|&&(x, y)| !inside(x, y)).count();
        println!(
            "{}: spring-coloured pixels off {red_off}, on {} ({stray} outside the glyph boxes)",
            preset.name(),
            red_on.len()
        );
        assert_eq!(red_off, 0, "{}: spring colour without springs", preset.name());
        assert!(red_on.len() > 50, "{}: springs barely drawn", preset.name());
        assert_eq!(stray, 0, "{}: spring-coloured pixels away from the springs", preset.name());
    }
    // A coil at the first sleeper behind the wheelset on the high rail, in the close-up.
    let settings = FrameSettings {
        view: View::Preset(ViewPreset::ContactLeft),
        width,
        height,
        colour: ColourBy::Plain,
        show_springs: true,
        ..Default::default()
    };
    let on = renderer.render(&scene, &settings).unwrap();
    let camera = settings.camera(&scene);
    let near = geometry.springs.iter().filter(|g| g.rail == 0 && (g.x + 0.3).abs() < 1e-9);
    let red_near: usize = near
        .map(|glyph| {
            let pixels: Vec<Vec2> = glyph
                .vertices
                .clone()
                .filter_map(|i| camera.project(geometry.position(i as usize), width, height))
                .collect();
            let low = pixels.iter().fold(Vec2::INFINITY, |a, p| a.min(*p)).max(Vec2::ZERO);
            let high =
                pixels.iter().fold(Vec2::NEG_INFINITY, |a, p| a.max(*p)).min(Vec2::new(width as f32, height as f32));
            let (x0, y0, x1, y1) = (low.x as u32, low.y as u32, high.x as u32, high.y as u32);
            (x0..x1)
                .flat_map(|x| (y0..y1).map(move |y| (x, y)))
                .filter(|&(x, y)| is_spring_colour(on.get_pixel(x, y)))
                .count()
        })
        .sum();
    println!("contact-left: {red_near} spring-coloured pixels in the boxes of the coils at x = -0.3 m");
    assert!(red_near > 20, "the coils next to the wheelset are not where they project");
}

/// The glyphs move with their rail: a synthetic translation u = (0, 0.3, 1)
/// of one rail node (per unit of φ, no rotation), at a sleeper, moves the
/// rail-end wire ring of each of that sleeper's coils by exactly s u (the
/// node's own DOFs, read from the shape vector), the fixed-end ring not at
/// all, and the ring halfway along the wire by s u / 2; the coils of other
/// sleepers stay put.
#[test]
fn spring_glyphs_follow_their_rail_node() {
    let model = &fixture().model;
    let x = 0.3;
    let rail = &model.rails[0];
    let node = *rail.nodes.iter().find(|&&n| (model.positions[n].x - x).abs() < 1e-9).expect("a node at the sleeper");
    let mut shape = vec![c64::new(0.0, 0.0); model.ndof];
    let d = model.first_dof[node];
    shape[d + 1] = c64::new(0.3, 0.0);
    shape[d + 2] = c64::new(1.0, 0.0);
    let u = Vec3::new(shape[d].re as f32, shape[d + 1].re as f32, shape[d + 2].re as f32);
    let scene = scene_with(Some(&shape));
    let scale = FrameSettings::default().displacement_scale(&scene);
    let geometry = scene.geometry();
    let moved = |i: u32| scene.displaced_position(i as usize, 0.0, scale) - geometry.position(i as usize);
    // Positions are f32: 1 µm is a few roundings of a coordinate under 2 m.
    let tolerance = 1e-6;
    let mut checked = 0;
    for glyph in &geometry.springs {
        let rings = glyph.vertices.len() as u32 / glyph.ring;
        let middle = glyph.vertices.start + (rings - 1) / 2 * glyph.ring;
        let t = ((rings - 1) / 2) as f32 / (rings - 1) as f32;
        let (top, bottom, half) = (glyph.rail_end_vertices(), glyph.fixed_end_vertices(), middle..middle + glyph.ring);
        let here = glyph.rail == 0 && (glyph.x - x).abs() < 1e-9;
        let expected = if here { scale as f32 * u } else { Vec3::ZERO };
        for i in top {
            assert!((moved(i) - expected).length() < tolerance, "{:?} rail end moved by {}", glyph.direction, moved(i));
        }
        for i in bottom {
            assert!(moved(i).length() < tolerance, "{:?} fixed end moved by {}", glyph.direction, moved(i));
        }
        for i in half {
            assert!((moved(i) - (1.0 - t) * expected).length() < tolerance, "middle moved by {}", moved(i));
        }
        checked += usize::from(here);
    }
    println!("displacement scale {scale:.4} m per unit; {checked} coils at the displaced node checked");
    let at_node = geometry.springs.iter().filter(|g| g.rail == 0 && (g.x - x).abs() < 1e-9);
    let directions: Vec<SpringDirection> = at_node.map(|g| g.direction).collect();
    assert_eq!(directions, [SpringDirection::Vertical, SpringDirection::Vertical, SpringDirection::Lateral]);
    assert_eq!(checked, 3);
}

/// show_sleepers = false removes the sleeper blocks: in the track view,
/// the pixels where the sleepers' top centres project (between the rails)
/// change for nearly every sleeper in the frame.
#[test]
fn sleepers_can_be_switched_off() {
    let scene = scene_with(None);
    let mut renderer = renderer();
    let (width, height) = (640, 360);
    let settings = FrameSettings {
        view: View::Preset(ViewPreset::Track),
        width,
        height,
        colour: ColourBy::Plain,
        ..Default::default()
    };
    let with = renderer.render(&scene, &settings).unwrap();
    let without = renderer.render(&scene, &FrameSettings { show_sleepers: false, ..settings.clone() }).unwrap();
    without.save(output_dir().join("track_without_sleepers.png")).unwrap();
    let geometry = scene.geometry();
    let sleepers = geometry.chunks.iter().find(|c| c.layer == Layer::Sleepers).expect("a sleeper chunk");
    let (centre_y, top) = (0.5 * (sleepers.low.y + sleepers.high.y), sleepers.high.z);
    let camera = settings.camera(&scene);
    let (mut in_frame, mut changed) = (0, 0);
    for support in RailLayout::new(&fixture().model.scenario).supports {
        let Some(px) = camera.project(Vec3::new(support.x as f32, centre_y, top), width, height) else { continue };
        if px.x < 0.0 || px.y < 0.0 || px.x >= width as f32 || px.y >= height as f32 {
            continue;
        }
        in_frame += 1;
        let (a, b) = (with.get_pixel(px.x as u32, px.y as u32), without.get_pixel(px.x as u32, px.y as u32));
        changed += usize::from((0..3).any(|c| (a[c] as i32 - b[c] as i32).abs() > 8));
    }
    println!("sleepers in frame {in_frame}, their top centres changed {changed}");
    assert!(in_frame > 20);
    assert!(changed as f64 >= 0.9 * in_frame as f64, "{changed} of {in_frame} sleepers removed");
}
