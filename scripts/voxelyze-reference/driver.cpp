// Reference driver around Voxelyze (built outside evovox; see README.md). Reads a scene:
//   nx ny nz  then nx*ny*nz material digits (0 empty, 1 muscle, 2 soft, 3 muscle-b, 4 stiff), x fastest
// args: scene_file nu dt settle cycles [window_begin window_end [seed jitter]]; dt < 0: that fraction of
// recommendedTimeStep(); cycles may be fractional (the end time, 4 Hz); with a seed > 0, each velocity component of
// every voxel is nudged by U(-jitter, jitter) m/s when actuation starts (an impulse over the first step), as evovox's
// `simulate --ensemble` does, so that Voxelyze's own distribution can be sampled (a window of -1 -1 is none)
#include "Voxelyze.h"
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <random>
#include <vector>
#include <chrono>
int main(int argc, char** argv) {
  if (argc < 6) { std::fprintf(stderr, "usage\n"); return 2; }
  FILE* f = std::fopen(argv[1], "r"); int nx, ny, nz; if (std::fscanf(f, "%d %d %d", &nx, &ny, &nz) != 3) return 2;
  std::vector<int> m(nx*ny*nz); for (auto& v : m) if (std::fscanf(f, "%1d", &v) != 1) return 2;
  double nu = atof(argv[2]); double dtf = atof(argv[3]); double settle = atof(argv[4]); double cycles = atof(argv[5]);
  double wb = argc > 7 ? atof(argv[6]) : -1, we = argc > 7 ? atof(argv[7]) : -1;
  const unsigned seed = argc > 9 ? static_cast<unsigned>(atoi(argv[8])) : 0u; const double jitter = argc > 9 ? atof(argv[9]) : 0.0;
  CVoxelyze Vx(0.01);
  CVX_Material* mats[5] = {nullptr};
  double E[5] = {0, 5e6, 5e6, 5e6, 5e8}; double cte[5] = {0, 0.01, 0, 0.01, 0};
  for (int k = 1; k <= 4; ++k) {
    mats[k] = Vx.addMaterial(E[k], 1e6); mats[k]->setPoissonsRatio(nu); mats[k]->setCte(cte[k]);
    mats[k]->setStaticFriction(1); mats[k]->setKineticFriction(0.5);
    mats[k]->setInternalDamping(1.0); mats[k]->setGlobalDamping(1.7378e-5); mats[k]->setCollisionDamping(0.8);
  }
  Vx.enableFloor(true); Vx.setGravity(1.0);
  std::vector<CVX_Voxel*> vox; std::vector<double> phase;
  for (int z = 0; z < nz; ++z) for (int y = 0; y < ny; ++y) for (int x = 0; x < nx; ++x) {
    int k = m[x + nx*(y + ny*z)]; if (!k) continue; vox.push_back(Vx.setVoxel(mats[k], x, y, z)); phase.push_back(k == 3 ? M_PI : 0.0);
  }
  double dt = dtf > 0 ? dtf : Vx.recommendedTimeStep() * (-dtf);
  auto com = [&]() { double c[3] = {0,0,0}; for (auto* v : vox) { c[0] += v->position().x; c[1] += v->position().y; c[2] += v->position().z; }
    for (double& x : c) x /= vox.size(); return std::vector<double>{c[0] + 0.005, c[1] + 0.005, c[2] + 0.005}; };
  double t = 0; long steps = 0;
  while (t + 0.5*dt < settle) { Vx.doTimeStep(dt); t += dt; ++steps; }
  auto s = com();
  std::printf("dt %.6g settled %.6f %.6f %.6f\n", dt, s[0]*1e3, s[1]*1e3, s[2]*1e3);
  double end = settle + cycles / 4.0; double zmin = 1e9, zmax = -1e9; double ta = 0;
  auto t0 = std::chrono::steady_clock::now(); long as = 0;
  std::mt19937_64 rng(seed); std::uniform_real_distribution<double> nudge(-jitter, jitter);
  bool first = seed > 0;
  while (t + 0.5*dt < end) {
    for (std::size_t i = 0; i < vox.size(); ++i) vox[i]->setTemperature(14.0 * std::sin(2*M_PI*4.0*ta + phase[i]));
    if (first) for (auto* v : vox) { const double m = v->material()->mass() / dt;
      v->external()->setForce(float(m*nudge(rng)), float(m*nudge(rng)), float(m*nudge(rng))); }
    Vx.doTimeStep(dt); t += dt; ta += dt; ++steps; ++as;
    if (first) { for (auto* v : vox) v->external()->setForce(0, 0, 0); first = false; }
    if (t >= wb && t <= we) { double z = com()[2]; zmin = std::min(zmin, z); zmax = std::max(zmax, z); }
  }
  double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto e = com();
  std::printf("end %.6f %.6f %.6f disp %.4f %.4f mm\n", e[0]*1e3, e[1]*1e3, e[2]*1e3, (e[0]-s[0])*1e3, (e[1]-s[1])*1e3);
  if (wb >= 0) std::printf("window zmin %.3f zmax %.3f p2p %.3f mm\n", zmin*1e3, zmax*1e3, (zmax-zmin)*1e3);
  if (cycles > 0) std::printf("speed %.3f M voxel-steps/s\n", vox.size() * as / secs / 1e6);
  // layer heights
  for (int z = 0; z < nz; ++z) { double h = 0; int c = 0; for (auto* v : vox) if (v->indexZ() == z) { h += v->position().z; ++c; } if (c) std::printf("layer %d %.3f\n", z, (h/c + 0.005)*1e3); }
}
