// Reference cantilever around Voxelyze (built outside evovox; see README.md): 10 voxels along x
// (L = 0.01 m), voxel 0 fixed, no floor, gravity, nu 0.35, Voxelyze's damping defaults of the
// other scenes; runs 20 s and prints the tip's (voxel 9's) z and x displacement at the end and
// their means from `window_begin` seconds to the end.
// args: E (Pa) density (kg/m^3) dt (s) window_begin (s)
#include "Voxelyze.h"
#include <cstdio>
#include <cstdlib>
int main(int argc, char** argv) {
  if (argc < 5) { std::fprintf(stderr, "usage: cantilever E density dt window_begin\n"); return 2; }
  const double E = atof(argv[1]), rho = atof(argv[2]), dt = atof(argv[3]), window = atof(argv[4]);
  CVoxelyze Vx(0.01);
  CVX_Material* m = Vx.addMaterial(E, rho);
  m->setPoissonsRatio(0.35); m->setInternalDamping(1.0); m->setGlobalDamping(1.7378e-5); m->setCollisionDamping(0.8);
  Vx.enableFloor(false); Vx.setGravity(1.0);
  CVX_Voxel* v[10];
  for (int x = 0; x < 10; ++x) v[x] = Vx.setVoxel(m, x, 0, 0);
  v[0]->external()->setFixedAll();
  const double x0 = v[9]->position().x, z0 = v[9]->position().z;
  double t = 0, sx = 0, sz = 0; long n = 0;
  while (t + 0.5 * dt < 20.0) {
    Vx.doTimeStep(dt); t += dt;
    if (t >= window) { sx += v[9]->position().x - x0; sz += v[9]->position().z - z0; ++n; }
  }
  std::printf("end: tip z %.4f x %.4f mm; mean from %.1f s: tip z %.4f x %.4f mm\n", 1e3 * (v[9]->position().z - z0),
              1e3 * (v[9]->position().x - x0), window, 1e3 * sz / n, 1e3 * sx / n);
}
