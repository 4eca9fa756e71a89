// The avatars' material: Lambert shading under one fixed light, with ambient (see flat.rs for why
// not the standard PBR material).
#import bevy_pbr::forward_io::VertexOutput

@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> base_color: vec4<f32>;

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
    let n = normalize(in.world_normal);
    // the light of the view's setup (from (2, 4, 3) towards the origin), plus a weaker fill from behind
    let key = max(dot(n, normalize(vec3<f32>(2.0, 4.0, 3.0))), 0.0);
    let fill = max(dot(n, normalize(vec3<f32>(-2.0, 1.0, -3.0))), 0.0);
    let light = 0.32 + 0.68 * key + 0.15 * fill;
    return vec4<f32>(base_color.rgb * light, base_color.a);
}
