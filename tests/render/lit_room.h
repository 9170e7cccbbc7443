#pragma once
// The smallest scene with every kind of ray in it: the inside of a diffuse
// sphere lit by a small emissive sphere, seen from its centre. For tests that
// need rays to trace and light to find, not a particular image.
#include <memory>

#include "render/scene_builder.h"

namespace tessera {

inline std::unique_ptr<Scene> litRoom() {
  SceneBuilder b;
  Material wall;
  wall.kdFactor = Color(0.5f);
  Material light;
  light.emission = Color(4.0f);
  b.addSphere(vec3(0.0f), 1.0f, b.addMaterial(wall), 16, /*inward=*/true);
  b.addSphere(vec3(0.2f, 0.5f, 0.1f), 0.15f, b.addMaterial(light), 8);
  Camera cam;
  cam.yfov = 1.2f;
  b.setCamera(cam);
  return b.build();
}

}  // namespace tessera
