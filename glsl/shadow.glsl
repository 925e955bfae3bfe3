// Shadow-map visibility, for passes that declare `GpuLightView views[]` and
// `sampler2DArrayShadow shadow_maps` (reverse depth, compare GREATER_OR_EQUAL, linear filtering:
// 2x2 percentage-closer filtering in hardware).
//
// Bias: the receiver moves VOXGI_SHADOW_NORMAL_OFFSET_TEXELS shadow-map texels along its normal
// before the lookup (normal offset), the texel's world size taken at the receiver's depth in
// the view; no depth bias is added.
#ifndef VOXGI_SHADOW
#define VOXGI_SHADOW

// 1 where `light` reaches p (normal n), 0 in its shadow, filtered in between.
float shadow_visibility(GpuLight light, vec3 p, vec3 n) {
    uint index = light_view_of(light, p);
    GpuLightView view = views[index];
    float view_depth = view.perspective != 0u ? max(dot(p - view.eye.xyz, view.forward.xyz), 0.0) : 1.0;
    vec3 receiver = p + n * (VOXGI_SHADOW_NORMAL_OFFSET_TEXELS * view.texel_scale * view_depth);
    vec4 clip = view.view_proj * vec4(receiver, 1.0);
    if (!(clip.w > 0.0)) {
        return 1.0;  // behind the view: outside what it covers
    }
    vec3 ndc = clip.xyz / clip.w;
    vec2 uv = ndc.xy * 0.5 + 0.5;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) {
        return 1.0;  // outside the map: nothing there casts a shadow
    }
    return texture(shadow_maps, vec4(uv, float(index), ndc.z));
}

#endif
