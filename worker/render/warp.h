#pragma once
// Warping uniform samples into directions and points (seed DIGEST items 7,
// 10, 11). Local directions have the frame's axis as +z. Every pdf is in
// solid angle unless the name says otherwise.
#include "math.h"

namespace tessera {

// Cosine-weighted hemisphere: phi = 2 pi u.x, cos(theta) = sqrt(u.y); pdf = cos(theta) / pi.
vec3 squareToCosineHemisphere(vec2 u);
float cosineHemispherePdf(float cosTheta);

// Phong lobe around the local z axis: cos(alpha) = u.y^(1/(e+1)), phi = 2 pi u.x;
// pdf = (e+1)/(2 pi) cos^e(alpha), over the whole sphere of directions.
vec3 squareToPhongLobe(vec2 u, float exponent);
float phongLobePdf(float cosAlpha, float exponent);

// Uniform barycentrics (b1, b2) on a triangle (b0 = 1 - b1 - b2); area pdf = 1/A.
vec2 squareToUniformTriangle(vec2 u);

// Uniform direction on the unit sphere; pdf = 1 / (4 pi).
vec3 squareToUniformSphere(vec2 u);

// cos^e(alpha) that stays exact for e up to 1e4 and cos near 1.
float powCos(float cosAlpha, float exponent);

}  // namespace tessera
