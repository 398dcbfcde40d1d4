// Lit, vertex-coloured geometry: terrain, track ribbons, the car.

struct Globals {
    view_proj: mat4x4<f32>,
    // xyz: direction towards the sun (normalised), w: ambient share.
    light: vec4<f32>,
    // xyz: camera position, w: fog distance (m); 0 disables fog.
    eye: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) color: vec4<f32>,
    @location(2) world: vec3<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = globals.view_proj * vec4<f32>(v.position, 1.0);
    out.normal = v.normal;
    out.color = v.color;
    out.world = v.position;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    // Colour alpha < 0.5 marks unlit geometry (lines, markers): shown as is.
    // Vertex colours are given in sRGB; light them in linear space.
    let base = pow(in.color.rgb, vec3<f32>(2.2));
    if (in.color.a < 0.5) {
        return vec4<f32>(base, 1.0);
    }
    let n = normalize(in.normal);
    let diffuse = max(dot(n, globals.light.xyz), 0.0);
    let ambient = globals.light.w;
    var rgb = base * (ambient + (1.0 - ambient) * diffuse);
    if (globals.eye.w > 0.0) {
        let d = distance(in.world, globals.eye.xyz);
        let haze = clamp(d / globals.eye.w, 0.0, 1.0);
        rgb = mix(rgb, vec3<f32>(0.52, 0.66, 0.80), haze * haze);
    }
    return vec4<f32>(rgb, 1.0);
}
