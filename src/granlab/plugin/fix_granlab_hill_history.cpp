/* granlab/hill/history: see fix_granlab_hill_history.h. Created by pair
   granlab/hill as "fix GRANLAB_HILL_HISTORY all granlab/hill/history". */

#include "fix_granlab_hill_history.h"

#include "atom.h"
#include "error.h"
#include "memory.h"
#include "neighbor.h"
#include "update.h"

#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

FixGranlabHillHistory::FixGranlabHillHistory(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), slots(nullptr), xbuild(nullptr), trigger(0.0)
{
  restart_peratom = 1;
  force_reneighbor = 1;
  next_reneighbor = -1;
  create_attribute = 1;
  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) set_arrays(i);
}

FixGranlabHillHistory::~FixGranlabHillHistory()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(slots);
  memory->destroy(xbuild);
}

int FixGranlabHillHistory::setmask()
{
  return POST_INTEGRATE | POST_NEIGHBOR;
}

void FixGranlabHillHistory::init()
{
  next_reneighbor = -1;
}

void FixGranlabHillHistory::setup_post_neighbor()
{
  post_neighbor();
}

void FixGranlabHillHistory::post_neighbor()
{
  double **x = atom->x;
  for (int i = 0; i < atom->nlocal; i++) {
    xbuild[i][0] = x[i][0];
    xbuild[i][1] = x[i][1];
    xbuild[i][2] = x[i][2];
  }
}

void FixGranlabHillHistory::post_integrate()
{
  if (trigger <= 0.0) return;
  double **x = atom->x;
  double worst = 0.0;
  for (int i = 0; i < atom->nlocal; i++) {
    const double dx = x[i][0] - xbuild[i][0], dy = x[i][1] - xbuild[i][1], dz = x[i][2] - xbuild[i][2];
    const double d2 = dx * dx + dy * dy + dz * dz;
    if (d2 > worst) worst = d2;
  }
  double all;
  MPI_Allreduce(&worst, &all, 1, MPI_DOUBLE, MPI_MAX, world);
  if (all > trigger * trigger) next_reneighbor = update->ntimestep;
}

double *FixGranlabHillHistory::find(int i, double tag) const
{
  double *s = slots[i];
  const int n = static_cast<int>(s[0]);
  for (int k = 0; k < n; k++)
    if (s[1 + SLOT * k] == tag) return &s[1 + SLOT * k + 2];
  return nullptr;
}

void FixGranlabHillHistory::store(int i, double tag, double step, const double *xi)
{
  double *s = slots[i];
  const int n = static_cast<int>(s[0]);
  int k = 0;
  while (k < n && s[1 + SLOT * k] != tag) k++;
  if (k == n) {
    if (n == MAXSLOTS)
      error->one(FLERR, "granlab/hill: a particle touches more than {} others at step {}; the bed is "
                 "overlapping badly (lower the time step)", MAXSLOTS, update->ntimestep);
    s[0] = n + 1;
  }
  double *slot = &s[1 + SLOT * k];
  slot[0] = tag;
  slot[1] = step;
  slot[2] = xi[0];
  slot[3] = xi[1];
  slot[4] = xi[2];
}

void FixGranlabHillHistory::purge(double step)
{
  for (int i = 0; i < atom->nlocal; i++) {
    double *s = slots[i];
    const int n = static_cast<int>(s[0]);
    int kept = 0;
    for (int k = 0; k < n; k++) {
      if (s[1 + SLOT * k + 1] != step) continue;
      if (kept != k) memcpy(&s[1 + SLOT * kept], &s[1 + SLOT * k], SLOT * sizeof(double));
      kept++;
    }
    s[0] = kept;
  }
}

void FixGranlabHillHistory::grow_arrays(int nmax)
{
  memory->grow(slots, nmax, WIDTH, "granlab/hill/history:slots");
  memory->grow(xbuild, nmax, 3, "granlab/hill/history:xbuild");
}

void FixGranlabHillHistory::copy_arrays(int i, int j, int)
{
  memcpy(slots[j], slots[i], (1 + SLOT * static_cast<int>(slots[i][0])) * sizeof(double));
  memcpy(xbuild[j], xbuild[i], 3 * sizeof(double));
}

void FixGranlabHillHistory::set_arrays(int i)
{
  slots[i][0] = 0.0;
  xbuild[i][0] = xbuild[i][1] = xbuild[i][2] = 0.0;
}

int FixGranlabHillHistory::pack_exchange(int i, double *buf)
{
  const int n = 1 + SLOT * static_cast<int>(slots[i][0]);
  memcpy(buf, slots[i], n * sizeof(double));
  return n;
}

int FixGranlabHillHistory::unpack_exchange(int nlocal, double *buf)
{
  const int n = 1 + SLOT * static_cast<int>(buf[0]);
  memcpy(slots[nlocal], buf, n * sizeof(double));
  return n;
}

int FixGranlabHillHistory::pack_restart(int i, double *buf)
{
  const int n = 1 + SLOT * static_cast<int>(slots[i][0]);
  buf[0] = n + 1;
  memcpy(&buf[1], slots[i], n * sizeof(double));
  return n + 1;
}

void FixGranlabHillHistory::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  const int n = 1 + SLOT * static_cast<int>(extra[nlocal][m]);
  memcpy(slots[nlocal], &extra[nlocal][m], n * sizeof(double));
}

int FixGranlabHillHistory::size_restart(int i)
{
  return 2 + SLOT * static_cast<int>(slots[i][0]);
}

int FixGranlabHillHistory::maxsize_restart()
{
  return 1 + WIDTH;
}

double FixGranlabHillHistory::memory_usage()
{
  return (double) atom->nmax * (WIDTH + 3) * sizeof(double);
}
