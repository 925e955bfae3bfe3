// An orthonormal frame around a unit normal without a singularity (Duff et al. 2017).
#ifndef VOXGI_TANGENT_FRAME
#define VOXGI_TANGENT_FRAME

mat3 tangent_frame(vec3 n) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float b = n.x * n.y * a;
    vec3 t = vec3(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    vec3 bitangent = vec3(b, s + n.y * n.y * a, -n.y);
    return mat3(t, bitangent, n);
}

#endif
