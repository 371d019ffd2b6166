/* How Python code of anat-mj learns the mjModel* and mjData* behind a mujoco.MjModel and
   mujoco.MjData without a private attribute of the bindings: MuJoCo hands them to every
   callback. anat_mj.native.compiled.mujoco_pointers installs anat_capture as mjcb_passive
   for one mj_passive call on the pair (then restores the callback and what mj_passive
   wrote) and reads the two pointers back here. */
#include <mujoco/mujoco.h>

static const mjModel* captured_m = NULL;
static const mjData* captured_d = NULL;

void anat_capture(const mjModel* m, mjData* d) {
  captured_m = m;
  captured_d = d;
}

void anat_capture_clear(void) {
  captured_m = NULL;
  captured_d = NULL;
}

const mjModel* anat_captured_model(void) { return captured_m; }

const mjData* anat_captured_data(void) { return captured_d; }
