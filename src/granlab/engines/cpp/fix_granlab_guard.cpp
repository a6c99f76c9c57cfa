/* granlab/guard: see fix_granlab_guard.h.

   fix ID all granlab/guard N limit [airborne M] */

#include "fix_granlab_guard.h"
#include "fix_granlab_body.h"

#include "atom.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "pair.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

FixGranlabGuard::FixGranlabGuard(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), limit(0.0), airborne(0), touching(nullptr), touched_at(nullptr), last(0.0), peak(0.0)
{
  if (narg != 5 && !(narg == 7 && strcmp(arg[5], "airborne") == 0))
    error->all(FLERR, "fix granlab/guard: expected N limit [airborne M]");
  nevery = utils::inumeric(FLERR, arg[3], false, lmp);
  limit = utils::numeric(FLERR, arg[4], false, lmp);
  if (narg == 7) airborne = utils::bnumeric(FLERR, arg[6], false, lmp);
  if (nevery <= 0 || limit <= 0.0 || airborne < 0)
    error->all(FLERR, "fix granlab/guard: N and limit must be > 0, M >= 0");
  vector_flag = 1;
  size_vector = 2;
  global_freq = 1;
  extvector = 0;
  peratom_flag = 1;
  size_peratom_cols = 0;
  peratom_freq = 1;
  maxexchange = 2;    // touching, touched_at
  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  for (int i = 0; i < atom->nlocal; i++) touching[i] = 0.0, touched_at[i] = NEVER;
  vector_atom = touching;
}

FixGranlabGuard::~FixGranlabGuard()
{
  atom->delete_callback(id, Atom::GROW);
  memory->destroy(touching);
  memory->destroy(touched_at);
}

int FixGranlabGuard::setmask()
{
  return END_OF_STEP;
}

void FixGranlabGuard::init()
{
  if (!force->pair) error->all(FLERR, "fix granlab/guard needs a pair style");
}

void FixGranlabGuard::setup(int)
{
  check();
}

void FixGranlabGuard::end_of_step()
{
  check();
}

void FixGranlabGuard::check()
{
  NeighList *list = force->pair->list;
  if (!list) return;
  double **x = atom->x;
  double *radius = atom->radius;
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++) touching[i] = 0.0;
  double worst = 0.0;
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const int *jlist = list->firstneigh[i];
    for (int jj = 0; jj < list->numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
      const double rsum = radius[i] + radius[j];
      const double r2 = dx * dx + dy * dy + dz * dz;
      if (r2 >= rsum * rsum) continue;
      touching[i] = 1.0;
      if (j < nlocal) touching[j] = 1.0;    // newton off: a ghost j is seen by its owner too
      const double frac = (rsum - sqrt(r2)) / (radius[i] < radius[j] ? radius[i] : radius[j]);
      if (frac > worst) worst = frac;
    }
  }
  // a particle resting on a body alone (on the plate's top face, the lid, the container's own
  // wall and base under granlab/body) is at rest on something too: not a splash in flight
  for (Fix *fix : modify->get_fix_by_style("^granlab/body$")) {
    const auto *body = dynamic_cast<FixGranlabBody *>(fix);
    if (!body) continue;
    for (int i = 0; i < nlocal; i++)
      if (body->touches(i)) touching[i] = 1.0;
  }
  // airborne M: touching within the last M steps counts (a stone skipping on the plate's top,
  // in contact every few hundred steps, is not in flight)
  const double now = static_cast<double>(update->ntimestep);
  for (int i = 0; i < nlocal; i++) {
    if (touching[i] > 0.0) touched_at[i] = now;
    else if (now - touched_at[i] <= airborne) touching[i] = 1.0;
  }
  MPI_Allreduce(&worst, &last, 1, MPI_DOUBLE, MPI_MAX, world);
  if (last > peak) peak = last;
  if (last > limit)
    error->all(FLERR,
               "granlab/guard: unstable: two particles overlap by {:.3g} of the smaller radius at step "
               "{} (limit {}); lower the time step",
               last, update->ntimestep, limit);
}

double FixGranlabGuard::compute_vector(int n)
{
  return n == 0 ? last : peak;
}

void FixGranlabGuard::grow_arrays(int nmax)
{
  memory->grow(touching, nmax, "granlab/guard:touching");
  memory->grow(touched_at, nmax, "granlab/guard:touched_at");
  vector_atom = touching;
}

void FixGranlabGuard::copy_arrays(int i, int j, int)
{
  touching[j] = touching[i];
  touched_at[j] = touched_at[i];
}

void FixGranlabGuard::set_arrays(int i)
{
  touching[i] = 0.0;
  touched_at[i] = NEVER;
}

int FixGranlabGuard::pack_exchange(int i, double *buf)
{
  buf[0] = touching[i];
  buf[1] = touched_at[i];
  return 2;
}

int FixGranlabGuard::unpack_exchange(int nlocal, double *buf)
{
  touching[nlocal] = buf[0];
  touched_at[nlocal] = buf[1];
  return 2;
}

double FixGranlabGuard::memory_usage()
{
  return (double) atom->nmax * sizeof(double);
}
