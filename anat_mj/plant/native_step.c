/* One control period of W plants (anat_mj/plant/stack.py), every world in one call.
   Each function is, world by world, what Plant.step does around its Python preparation,
   in the same order: the command into ctrl, then mj_step2 and mj_step1 (the hooks'
   inputs already prepared), the instability check and the readings, so every world's
   MjData goes through the same calls as in Plant.step. A world whose flag in `live` is
   0 is skipped. Stacks are C-contiguous (W, n) rows. */
#include <mujoco/mujoco.h>

/* One world: its plant's private MjModel and MjData. */
typedef struct {
  const mjModel* m;
  mjData* d;
} World;

/* The worlds and the stacks of one PlantStack (one argument: one conversion per call
   from Python). */
typedef struct {
  int count;
  int n;
  int ctrl_adr; /* ctrl index of q1's actuator */
  int adr;      /* sensordata index of q1's encoder */
  const World* worlds;
  const unsigned char* live;
  const double* tau;
  double* y;
  unsigned char* bad;
  double* times;
  double* q;
  double* qd;
  double* tau_act;
} Stack;

int anat_step_world_size(void) { return (int)sizeof(World); }
int anat_step_stack_size(void) { return (int)sizeof(Stack); }

/* ctrl[ctrl_adr + i] = tau[w, i]. */
void anat_commands(const Stack* s) {
  int n = s->n;
  for (int w = 0; w < s->count; w++) {
    if (!s->live[w]) continue;
    double* ctrl = s->worlds[w].d->ctrl + s->ctrl_adr;
    for (int i = 0; i < n; i++) ctrl[i] = s->tau[w * n + i];
  }
}

/* mj_step2 then mj_step1; bad[w] = 1 where MuJoCo raised an instability warning (what
   Plant._check tests), else y[w] = the encoder readings sensordata[adr .. adr + n);
   times[w] = d->time either way; the truth rows q[w] = qpos, qd[w] = qvel and
   tau_act[w] = qfrc_actuator (nq = nv = n). */
void anat_physics(const Stack* s) {
  int n = s->n, adr = s->adr;
  double *y = s->y, *times = s->times, *q = s->q, *qd = s->qd, *tau_act = s->tau_act;
  unsigned char* bad = s->bad;
  for (int w = 0; w < s->count; w++) {
    if (!s->live[w]) continue;
    const mjModel* m = s->worlds[w].m;
    mjData* d = s->worlds[w].d;
    mj_step2(m, d);
    mj_step1(m, d);
    bad[w] = d->warning[mjWARN_BADQPOS].number || d->warning[mjWARN_BADQVEL].number ||
             d->warning[mjWARN_BADQACC].number || d->warning[mjWARN_BADCTRL].number;
    times[w] = d->time;
    if (!bad[w])
      for (int i = 0; i < n; i++) y[w * n + i] = d->sensordata[adr + i];
    for (int i = 0; i < n; i++) q[w * n + i] = d->qpos[i];
    for (int i = 0; i < n; i++) qd[w * n + i] = d->qvel[i];
    for (int i = 0; i < n; i++) tau_act[w * n + i] = d->qfrc_actuator[i];
  }
}
