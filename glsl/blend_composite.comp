#version 460
#extension GL_GOOGLE_include_directive : require
// Blend composite (src/passes/blend_composite.rs): on a device that cannot blend into the lit
// image's format, the alpha-blended meshes were blended into a layer of their own (RGBA16F, whose
// blending every device has), cleared to (0, 0, 0, 1): rgb holds c = Σ over the layers back to front,
// each α·src + (1 − α)·c, and alpha what shows through, t = Π (1 − α). Over the lit image that is
// image = c + t·image, alpha a = (1 − t) + t·a — what blending each layer into the image computes.

layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0, rgba16f) uniform readonly image2D blend_layer;
layout(set = 0, binding = 1, rgba32f) uniform image2D lit_image;

// The dispatch piece's first workgroup: a grid past maxComputeWorkGroupCount is dispatched in
// pieces, each a plain vkCmdDispatch whose gl_WorkGroupID starts at 0.
layout(push_constant) uniform Params {
    uvec2 first_group;
};

void main() {
    ivec2 p = ivec2((gl_WorkGroupID.xy + first_group) * gl_WorkGroupSize.xy + gl_LocalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(lit_image)))) return;
    vec4 layer = imageLoad(blend_layer, p);
    // Nothing blended here (c = 0, t = 1): the lit image stays as it is, bit for bit.
    if (layer == vec4(0.0, 0.0, 0.0, 1.0)) return;
    vec4 below = imageLoad(lit_image, p);
    imageStore(lit_image, p, vec4(layer.rgb + layer.a * below.rgb, (1.0 - layer.a) + layer.a * below.a));
}
