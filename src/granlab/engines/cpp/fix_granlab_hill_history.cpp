/* granlab/hill/history: see fix_granlab_hill_history.h. Created by pair
   granlab/hill as "fix GRANLAB_HILL_HISTORY all granlab/hill/history". */

#include "fix_granlab_hill_history.h"

#include "atom.h"
#include "error.h"
#include "memory.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair_granlab_hill.h"
#include "update.h"

#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

FixGranlabHillHistory::FixGranlabHillHistory(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), list(nullptr), owner(nullptr), slots(nullptr), xbuild(nullptr), trigger(0.0), aligned(nullptr),
    touch(nullptr), first(nullptr), naligned(0), maxaligned(0), maxfirst(0), mapped(false), dirty(false), hold(false)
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
  memory->destroy(aligned);
  memory->destroy(touch);
  memory->destroy(first);
}

int FixGranlabHillHistory::setmask()
{
  return PRE_EXCHANGE | POST_INTEGRATE | POST_NEIGHBOR | POST_RUN;
}

// init() comes before every setup and before write_restart moves atoms between ranks: the
// overlaps go to the slots while the list still matches the atoms. The list stays mapped: a
// 'run pre no' after it (no setup) keeps the list and its overlaps, and a setup rebuilds both
void FixGranlabHillHistory::init()
{
  next_reneighbor = -1;
  ensure_packed();
}

// ---- list-aligned overlaps <-> per-particle slots ---------------------------------------

void FixGranlabHillHistory::add(int i, double tag, const double *xi, double sign)
{
  double *s = slots[i];
  const int n = static_cast<int>(s[0]);
  if (n == MAXSLOTS)
    error->one(FLERR, "granlab/hill: a particle touches (or is bridged to) more than {} others at step {}; "
               "the bed is overlapping badly (lower the time step)", MAXSLOTS, update->ntimestep);
  double *slot = &s[1 + SLOT * n];
  slot[0] = tag;
  slot[1] = sign * xi[0], slot[2] = sign * xi[1], slot[3] = sign * xi[2];
  s[0] = n + 1;
}

int FixGranlabHillHistory::find(int i, double tag) const
{
  const double *s = slots[i];
  const int n = static_cast<int>(s[0]);
  for (int k = 0; k < n; k++)
    if (s[1 + SLOT * k] == tag) return k;
  return -1;
}

// the touching pairs of the current list into the owned particles' slots
void FixGranlabHillHistory::pack_slots()
{
  if (!mapped || !list) return;    // the slots are all there is (a restart, a fresh start)
  const int nlocal = atom->nlocal;
  tagint *tag = atom->tag;
  for (int i = 0; i < nlocal; i++) slots[i][0] = 0.0;
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const int *jlist = list->firstneigh[i];
    for (int jj = 0; jj < near_end(i); jj++) {
      if (!touched(i, jj)) continue;
      const int j = jlist[jj] & NEIGHMASK;
      const double *xi = overlap(i, jj);
      add(i, static_cast<double>(tag[j]), xi, 1.0);
      if (j < nlocal) add(j, static_cast<double>(tag[i]), xi, -1.0);
    }
  }
  static const double none[3] = {0.0, 0.0, 0.0};    // a pair apart has no tangential overlap
  for (const Held &b : held)
    if (b.alive) add(b.i, static_cast<double>(b.partner), none, 1.0);
  dirty = false;
}

// the pairs that can touch before the next build come first in i's list (the pair style's
// trim_list): only they have an entry here; the others were not touching at the build either
int FixGranlabHillHistory::near_end(int i) const
{
  return owner ? owner->near_end(i) : list->numneigh[i];
}

void FixGranlabHillHistory::ensure_packed()
{
  if (dirty) pack_slots();
}

// the end of a run: the slots get the overlaps (FixNeighHistory does the same), so that
// commands between runs that move atoms within the arrays (delete_atoms, write_restart on
// several ranks; LAMMPS then needs a setup, which rebuilds the list from the slots) lose
// nothing. The list, its overlaps and the held bridges stay: a 'run pre no' goes on with them
// and packs them again at its first rebuild (clearing them here sent every 'pre no' run back
// to the overlaps of the previous run's end at that rebuild)
void FixGranlabHillHistory::post_run()
{
  ensure_packed();
}

void FixGranlabHillHistory::setup_pre_exchange()
{
  pre_exchange();
}

void FixGranlabHillHistory::pre_exchange()
{
  ensure_packed();
  mapped = false;    // the list is about to change
}

void FixGranlabHillHistory::setup_post_neighbor()
{
  post_neighbor();
}

// the new list's overlaps from the slots (a pair may now be listed under either particle)
void FixGranlabHillHistory::post_neighbor()
{
  double **x = atom->x;
  for (int i = 0; i < atom->nlocal; i++) xbuild[i][0] = x[i][0], xbuild[i][1] = x[i][1], xbuild[i][2] = x[i][2];
  if (!list) return;
  if (owner) owner->trim_list();
  const int nlocal = atom->nlocal;
  tagint *tag = atom->tag;
  if (atom->nmax > maxfirst) {
    maxfirst = atom->nmax;
    memory->destroy(first);
    memory->create(first, maxfirst, "granlab/hill/history:first");
  }
  naligned = 0;
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    first[i] = naligned;
    naligned += near_end(i);
  }
  if (naligned > maxaligned) {
    maxaligned = naligned + naligned / 4 + 16;
    memory->destroy(aligned);
    memory->destroy(touch);
    memory->create(aligned, 3 * maxaligned, "granlab/hill/history:aligned");
    memory->create(touch, maxaligned, "granlab/hill/history:touch");
  }
  // which slots found a listed pair (MAXSLOTS = 64: one bit each)
  if (hold) listed.assign(nlocal, 0);
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const int *jlist = list->firstneigh[i];
    for (int jj = 0; jj < near_end(i); jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      double *xi = overlap(i, jj);
      const int ki = find(i, static_cast<double>(tag[j]));
      const int kj = j < nlocal && (ki < 0 || hold) ? find(j, static_cast<double>(tag[i])) : -1;
      const double *old = ki >= 0 ? overlap_in(i, ki) : (kj >= 0 ? overlap_in(j, kj) : nullptr);
      const double sign = ki >= 0 ? 1.0 : -1.0;
      touched(i, jj) = old != nullptr;
      if (old) xi[0] = sign * old[0], xi[1] = sign * old[1], xi[2] = sign * old[2];
      else xi[0] = xi[1] = xi[2] = 0.0;
      if (hold && ki >= 0) listed[i] |= uint64_t(1) << ki;
      if (hold && kj >= 0) listed[j] |= uint64_t(1) << kj;
    }
  }
  // a bridged pair no longer listed (apart by more than the skin): held by each of its owned atoms
  held.clear();
  if (hold)
    for (int i = 0; i < nlocal; i++)
      for (int k = 0; k < static_cast<int>(slots[i][0]); k++)
        if (!(listed[i] >> k & 1))
          held.push_back({i, static_cast<tagint>(slots[i][1 + SLOT * k]), true});
  mapped = true;
  dirty = false;    // the slots still hold these overlaps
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

// ---- per-atom storage: grows, migrates and restarts with the atoms ---------------------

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
  ensure_packed();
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
  ensure_packed();
  return 2 + SLOT * static_cast<int>(slots[i][0]);
}

int FixGranlabHillHistory::maxsize_restart()
{
  return 1 + WIDTH;
}

double FixGranlabHillHistory::memory_usage()
{
  return (double) atom->nmax * (WIDTH + 3) * sizeof(double) + (double) maxaligned * (3 * sizeof(double) + 1) +
         (double) held.capacity() * sizeof(Held);
}
