/* Prints the byte offsets of the mjModel / mjData fields hirl reads, one
   "struct.field offset" per line, from the real MuJoCo headers. Compiled and
   compared with src/env/backends/mujoco/layout.rs by tests/mujoco_layout.rs. */
#include <stddef.h>
#include <stdio.h>
#include <mujoco/mujoco.h>

#define M(f) printf("mjModel.%s %zu\n", #f, offsetof(mjModel, f))
#define D(f) printf("mjData.%s %zu\n", #f, offsetof(mjData, f))

int main(void) {
  printf("mjVERSION_HEADER %d\n", mjVERSION_HEADER);
  printf("sizeof.mjModel %zu\n", sizeof(mjModel));
  printf("sizeof.mjData %zu\n", sizeof(mjData));
  M(nq); M(nv); M(nu); M(na); M(nbody); M(nsite); M(ntendon);
  M(opt.timestep);
  M(qpos0); M(body_mass); M(actuator_ctrlrange);
  D(time);
  D(qpos); D(qvel); D(act); D(ctrl);
  D(xpos); D(xipos); D(site_xpos);
  D(cinert); D(cvel); D(cfrc_ext);
  D(qfrc_actuator); D(qfrc_constraint);
  D(ten_length); D(ten_velocity);
  return 0;
}
