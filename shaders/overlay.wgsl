// Screen-space overlay (legend, labels): positions in pixels, flat colours.

struct Screen {
    size_px: vec4<f32>,
};

@group(0) @binding(0) var<uniform> screen: Screen;

struct VertexIn {
    @location(0) position_px: vec2<f32>,
    @location(1) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    let ndc = vec2<f32>(v.position_px.x / screen.size_px.x * 2.0 - 1.0, 1.0 - v.position_px.y / screen.size_px.y * 2.0);
    out.clip = vec4<f32>(ndc, 0.0, 1.0);
    out.color = v.color;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    // Colours are given in sRGB; the target encodes linear values to sRGB.
    return vec4<f32>(pow(in.color.rgb, vec3<f32>(2.2)), in.color.a);
}
