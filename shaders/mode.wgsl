// Animated complex mode shapes: u(θ) = s · Re(φ e^{iθ}) = s (Re φ cos θ − Im φ sin θ)
// per vertex, from the vertex's Re/Im displacement and tangent derivatives.

struct Frame {
    view_proj: mat4x4<f32>,
    // xyz: eye position, m.
    eye: vec4<f32>,
    // xyz: unit direction towards the key light.
    light: vec4<f32>,
    // cos θ, sin θ, displacement scale s (m per unit of φ), 1 / colour range.
    motion: vec4<f32>,
    // x: colour mode (0: |u(θ)|, 1: |φ| envelope, 2: plain steel); y: 1 when the
    // target is not sRGB and the shader must encode.
    style: vec4<u32>,
    // Colour bar rectangle in NDC: x0, y0, x1, y1.
    bar: vec4<f32>,
    // Ghost (undeformed wireframe) colour, straight alpha.
    ghost_colour: vec4<f32>,
    // Frame width and height, pixels.
    viewport: vec4<f32>,
    // Overlay image: top-left corner and size, pixels.
    overlay: vec4<f32>,
}

@group(0) @binding(0) var<uniform> frame: Frame;
// The overlay image (a caption panel), sRGB texture read as linear light.
@group(1) @binding(0) var overlay_image: texture_2d<f32>;

struct StaticIn {
    @location(0) position: vec3<f32>,
    @location(1) tangent_a: vec3<f32>,
    @location(2) tangent_b: vec3<f32>,
    @location(3) surface: u32,
}

struct ModalIn {
    @location(4) re_u: vec3<f32>,
    @location(5) im_u: vec3<f32>,
    @location(6) re_da: vec3<f32>,
    @location(7) im_da: vec3<f32>,
    @location(8) re_db: vec3<f32>,
    @location(9) im_db: vec3<f32>,
}

struct SurfaceOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) albedo: vec3<f32>,
}

// matplotlib's viridis colour map (perceptually uniform, readable in grey and
// by colour-blind viewers) as Matt Zucker's degree-6 polynomial fit
// (shadertoy.com/view/WlfXRN), sRGB-encoded. Checked against viridis at
// t = 0, ¼, ½, ¾, 1 (#440154, #3b528b, #21918c, #5ec962, #fde725): within 0.02.
fn viridis(t_in: f32) -> vec3<f32> {
    let t = clamp(t_in, 0.0, 1.0);
    let c0 = vec3<f32>(0.2777273272234177, 0.005407344544966578, 0.3340998053353061);
    let c1 = vec3<f32>(0.1050930431085774, 1.404613529898575, 1.384590162594685);
    let c2 = vec3<f32>(-0.3308618287255563, 0.214847559468213, 0.09509516302823659);
    let c3 = vec3<f32>(-4.634230498983486, -5.799100973351585, -19.33244095627987);
    let c4 = vec3<f32>(6.228269936347081, 14.17993336680509, 56.69055260068105);
    let c5 = vec3<f32>(4.776384997670288, -13.74514537774601, -65.35303263337234);
    let c6 = vec3<f32>(-5.435455855934631, 4.645852612178535, 26.3124352495832);
    return clamp(c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * (c5 + t * c6))))), vec3<f32>(0.0), vec3<f32>(1.0));
}

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    return select(pow((c + 0.055) / 1.055, vec3<f32>(2.4)), c / 12.92, c <= vec3<f32>(0.04045));
}

fn linear_to_srgb(c: vec3<f32>) -> vec3<f32> {
    return select(1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055, c * 12.92, c <= vec3<f32>(0.0031308));
}

// Lighting is computed in linear light; a non-sRGB target gets encoded here.
fn to_target(linear: vec3<f32>) -> vec3<f32> {
    if frame.style.y == 1u {
        return linear_to_srgb(linear);
    }
    return linear;
}

fn at_phase(re: vec3<f32>, im: vec3<f32>) -> vec3<f32> {
    return re * frame.motion.x - im * frame.motion.y;
}

// Largest |Re(φ e^{iθ})| over θ: the larger singular value of [Re, Im].
fn envelope(re: vec3<f32>, im: vec3<f32>) -> f32 {
    let a = dot(re, re);
    let b = dot(im, im);
    let c = dot(re, im);
    return sqrt(0.5 * (a + b) + sqrt(0.25 * (a - b) * (a - b) + c * c));
}

@vertex
fn vs_surface(s: StaticIn, m: ModalIn) -> SurfaceOut {
    let scale = frame.motion.z;
    let u = at_phase(m.re_u, m.im_u);
    let world = s.position + scale * u;
    // Deformed tangents, to first order in the displacement: the normal follows the mode.
    let a = s.tangent_a + scale * at_phase(m.re_da, m.im_da);
    let b = s.tangent_b + scale * at_phase(m.re_db, m.im_db);
    var albedo = vec3<f32>(0.62, 0.63, 0.66);
    if s.surface == 0u {
        if frame.style.x == 0u {
            albedo = srgb_to_linear(viridis(length(u) * frame.motion.w));
        } else if frame.style.x == 1u {
            albedo = srgb_to_linear(viridis(envelope(m.re_u, m.im_u) * frame.motion.w));
        }
    } else if s.surface == 1u {
        albedo = vec3<f32>(0.32, 0.30, 0.28);
    } else if s.surface == 3u {
        // Spring glyphs: painted red-orange, a hue the colour map never takes.
        albedo = vec3<f32>(0.55, 0.10, 0.03);
    } else {
        albedo = vec3<f32>(0.16, 0.14, 0.12);
    }
    var out: SurfaceOut;
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    out.normal = cross(a, b);
    out.albedo = albedo;
    return out;
}

@fragment
fn fs_surface(v: SurfaceOut) -> @location(0) vec4<f32> {
    let to_eye = normalize(frame.eye.xyz - v.world);
    var n = normalize(v.normal);
    // Two-sided: open rail ends and thin parts seen from behind stay lit.
    if dot(n, to_eye) < 0.0 {
        n = -n;
    }
    let l = frame.light.xyz;
    let key = max(dot(n, l), 0.0);
    let fill = max(dot(n, to_eye), 0.0);
    let specular = pow(max(dot(n, normalize(l + to_eye)), 0.0), 48.0);
    let colour = v.albedo * (0.12 + 0.68 * key + 0.30 * fill) + vec3<f32>(0.18 * specular);
    return vec4<f32>(to_target(colour), 1.0);
}

// Undeformed wireframe. Pulled 0.2 % of its distance towards the eye so that
// it wins the depth test against the undeformed surface it lies on.
@vertex
fn vs_ghost(s: StaticIn) -> @builtin(position) vec4<f32> {
    let p = s.position + 0.002 * (frame.eye.xyz - s.position);
    return frame.view_proj * vec4<f32>(p, 1.0);
}

@fragment
fn fs_ghost() -> @location(0) vec4<f32> {
    return vec4<f32>(to_target(frame.ghost_colour.rgb), frame.ghost_colour.a);
}

struct BarOut {
    @builtin(position) clip: vec4<f32>,
    // Colour-map value along the bar; negative on the frame around it.
    @location(0) value: f32,
}

fn quad_corner(index: u32) -> vec2<f32> {
    return array<vec2<f32>, 6>(
        vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 0.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 1.0), vec2<f32>(0.0, 1.0),
    )[index % 6u];
}

// The colour bar: a dark frame (vertices 0–5) and the gradient (6–11), bottom = 0.
@vertex
fn vs_bar(@builtin(vertex_index) index: u32) -> BarOut {
    let corner = quad_corner(index);
    var low = frame.bar.xy;
    var high = frame.bar.zw;
    var out: BarOut;
    out.value = corner.y;
    if index < 6u {
        let border = 0.1 * (high.x - low.x);
        low -= vec2<f32>(border, border * 0.5);
        high += vec2<f32>(border, border * 0.5);
        out.value = -1.0;
    }
    out.clip = vec4<f32>(mix(low, high, corner), 0.0, 1.0);
    return out;
}

@fragment
fn fs_bar(v: BarOut) -> @location(0) vec4<f32> {
    if v.value < 0.0 {
        return vec4<f32>(to_target(vec3<f32>(0.02)), 1.0);
    }
    return vec4<f32>(to_target(srgb_to_linear(viridis(v.value))), 1.0);
}

// The overlay, copied pixel for pixel (no filtering) and alpha-blended.
@vertex
fn vs_overlay(@builtin(vertex_index) index: u32) -> @builtin(position) vec4<f32> {
    let pixel = frame.overlay.xy + quad_corner(index) * frame.overlay.zw;
    let ndc = vec2<f32>(2.0 * pixel.x / frame.viewport.x - 1.0, 1.0 - 2.0 * pixel.y / frame.viewport.y);
    return vec4<f32>(ndc, 0.0, 1.0);
}

@fragment
fn fs_overlay(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let texel = textureLoad(overlay_image, vec2<i32>(floor(position.xy - frame.overlay.xy)), 0);
    return vec4<f32>(to_target(texel.rgb), texel.a);
}
