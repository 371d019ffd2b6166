/* The nominal-model evaluations and per-tick row copies of a lockstep batch, every
   world in one call.

   Each function is, world by world, the chain of MuJoCo calls and the arithmetic of its
   Python original, in the same order, so the results are bit-identical:
     anat_accelerations: ModelEvaluator.acceleration_at_qpos (anat_mj/observers/dynamics.py)
     anat_mul_m:         ModelEvaluator.mul_m
     anat_dynamics:      NominalModel.dynamics (anat_mj/model/nominal.py)
   A world whose flag in `active` is 0 is skipped. Built with -ffp-contract=off. */
#include <math.h>
#include <string.h>

#include <mujoco/mujoco.h>

typedef struct {
  const mjModel* m;
  mjData* d;
  const double* in1; /* accelerations: q̇; mul_m: z; dynamics: q */
  const double* in2; /* accelerations: τ; dynamics: q̇ */
  double* out1;      /* accelerations: q̈; mul_m: M z; dynamics: M (n×n) */
  double* out2;      /* accelerations: h scratch; dynamics: h */
  double* out3;      /* accelerations: rhs scratch; dynamics: a second copy of h, or NULL */
} Eval;

int anat_eval_size(void) { return (int)sizeof(Eval); }

/* q̈ = M(q)⁻¹ (τ − C q̇ − G − D q̇) at the qpos already in d; M stays factorised. */
void anat_accelerations(int count, const Eval* evals, const unsigned char* active) {
  for (int w = 0; w < count; w++) {
    if (!active[w]) continue;
    const Eval* e = &evals[w];
    const mjModel* m = e->m;
    mjData* d = e->d;
    int n = m->nv;
    for (int i = 0; i < n; i++) d->qvel[i] = e->in1[i];
    mj_kinematics(m, d);
    mj_comPos(m, d);
    mj_crb(m, d);
    mj_factorM(m, d);
    mj_comVel(m, d);
    mj_rne(m, d, 0, e->out2);
    mj_passive(m, d);
    for (int i = 0; i < n; i++) e->out3[i] = e->in2[i] - e->out2[i];
    for (int i = 0; i < n; i++) e->out3[i] += d->qfrc_passive[i];
    mj_solveM(m, d, e->out1, e->out3, 1);
  }
}

/* M z at the configuration of the last anat_accelerations. */
void anat_mul_m(int count, const Eval* evals, const unsigned char* active) {
  for (int w = 0; w < count; w++) {
    if (!active[w]) continue;
    const Eval* e = &evals[w];
    mj_mulM(e->m, e->d, e->out1, e->in1);
  }
}

/* M(q) and C q̇ + G + D q̇ at (q, q̇). */
void anat_dynamics(int count, const Eval* evals, const unsigned char* active) {
  for (int w = 0; w < count; w++) {
    if (!active[w]) continue;
    const Eval* e = &evals[w];
    const mjModel* m = e->m;
    mjData* d = e->d;
    int n = m->nv;
    for (int i = 0; i < n; i++) d->qpos[i] = e->in1[i];
    for (int i = 0; i < n; i++) d->qvel[i] = e->in2[i];
    mj_kinematics(m, d);
    mj_comPos(m, d);
    mj_crb(m, d);
    mj_fullM(m, d, e->out1);
    mj_comVel(m, d);
    mj_rne(m, d, 0, e->out2);
    mj_passive(m, d);
    for (int i = 0; i < n; i++) e->out2[i] -= d->qfrc_passive[i];
    if (e->out3 != NULL)
      for (int i = 0; i < n; i++) e->out3[i] = e->out2[i];
  }
}

/* One array copied into a row of another: bytes from src to dst + row·stride, where
   row is k, or k mod `rows` for a ring buffer of that many rows. */
typedef struct {
  const char* src;
  char* dst;
  long stride; /* bytes from one row of dst to the next (0: always the same row) */
  long bytes;
  long world;
  long rows; /* > 0: a ring buffer of this many rows */
} Copy;

int anat_copy_size(void) { return (int)sizeof(Copy); }

/* Every copy of a world whose flag in `live` is set, at row k, in table order. */
void anat_copy_rows(int count, const Copy* copies, long k, const unsigned char* live) {
  for (int i = 0; i < count; i++) {
    const Copy* c = &copies[i];
    if (!live[c->world]) continue;
    long row = c->rows > 0 ? k % c->rows : k;
    memcpy(c->dst + row * c->stride, c->src, (size_t)c->bytes);
  }
}

/* One world's physics: its true model and data. */
typedef struct {
  const mjModel* m;
  mjData* d;
} World;

int anat_world_size(void) { return (int)sizeof(World); }

/* Plant.step's physics for every live world, in world order: mj_step2 then mj_step1
   (the hooks' inputs already prepared), and bad[w] = 1 where MuJoCo raised an
   instability warning (what Plant._check tests); times[w] is then its time. */
void anat_physics(int count, const World* worlds, const unsigned char* live,
                  unsigned char* bad, double* times) {
  for (int w = 0; w < count; w++) {
    if (!live[w]) continue;
    const mjModel* m = worlds[w].m;
    mjData* d = worlds[w].d;
    mj_step2(m, d);
    mj_step1(m, d);
    bad[w] = d->warning[mjWARN_BADQPOS].number || d->warning[mjWARN_BADQVEL].number ||
             d->warning[mjWARN_BADQACC].number || d->warning[mjWARN_BADCTRL].number;
    times[w] = d->time;
  }
}

/* Encoders.prepare and NativeWorld.prepare_sensors (plant/native.py) for the worlds
   whose sensor hook reads only the encoder row and the step index (no sensor fault, no
   bias walk): their int64 control arrays get control[0] = row (C_ROW) and control[1]
   = k (C_K), for every world marked on. */
void anat_encoder_rows(int count, long long* const* controls, const unsigned char* on,
                       long long row, long long k) {
  for (int w = 0; w < count; w++) {
    if (!on[w]) continue;
    controls[w][0] = row;
    controls[w][1] = k;
  }
}

/* One world's single-component sine reference (reference.py _Sines._sample_one). */
typedef struct {
  long n;
  double period; /* the control period: t = k · period */
  double omega0;
  const unsigned char* flat; /* a joint at its offset, with zero rate */
  const double* offset;
  const double* phase;
  const double* amp;
  const double* amp_omega;
  const double* amp_omega2;
  double* q;
  double* qd;
  double* qdd;
} Sines;

int anat_sines_size(void) { return (int)sizeof(Sines); }

/* libm's sin and cos through pointers: a compiler may not merge the two calls into one
   sincos, so each is the function math.sin and math.cos call. */
static double (*volatile sin_fn)(double) = sin;
static double (*volatile cos_fn)(double) = cos;

/* Every live world's reference at tick k, as _Sines._sample_one gives it. */
void anat_sines(int count, const Sines* worlds, long k, const unsigned char* live) {
  for (int w = 0; w < count; w++) {
    if (!live[w]) continue;
    const Sines* s = &worlds[w];
    double t = (double)k * s->period;
    double wt = s->omega0 * t;
    for (long j = 0; j < s->n; j++) {
      if (s->flat[j]) {
        s->q[j] = s->offset[j];
        s->qd[j] = 0.0;
        s->qdd[j] = 0.0;
        continue;
      }
      double x = wt + s->phase[j];
      double sx = sin_fn(x);
      s->q[j] = s->offset[j] + s->amp[j] * sx;
      s->qd[j] = 0.0 + s->amp_omega[j] * cos_fn(x);
      s->qdd[j] = 0.0 + s->amp_omega2[j] * sx;
    }
  }
}

/* out ← where(ok, a, b): one world's position feedback (the reading where its sensor
   is believed, the estimate elsewhere), as _Loop.decide's two copies give it. */
typedef struct {
  long n;
  const unsigned char* ok;
  const double* a;
  const double* b;
  double* out;
  long world;
} Select;

int anat_select_size(void) { return (int)sizeof(Select); }

void anat_select(int count, const Select* rows, const unsigned char* live) {
  for (int i = 0; i < count; i++) {
    const Select* s = &rows[i];
    if (!live[s->world]) continue;
    for (long j = 0; j < s->n; j++) s->out[j] = s->ok[j] ? s->a[j] : s->b[j];
  }
}
