/* granlab: per-atom contact history of pair granlab/hill (the wheel ships no
   fix_neigh_history.h). Each particle keeps up to MAXSLOTS contacts: the
   partner's tag, the step it was last touched and the effective tangential
   overlap (memo eq. 11), stored on both particles of an owned pair (with
   opposite sign), so the neighbour list may list the pair under either one.
   Slots not touched in a step are dropped: the overlap is zeroed when the
   contact opens. The slots migrate with their atoms and go to restart files.

   It also forces a neighbour-list rebuild when a particle has moved half of
   (skin - moisture reach) since the last one: LAMMPS rebuilds at skin/2,
   which keeps only touching pairs in a size-based list, and the moisture
   term acts up to its reach beyond contact. */

#ifndef GRANLAB_FIX_HILL_HISTORY_H
#define GRANLAB_FIX_HILL_HISTORY_H

#include "fix.h"

namespace LAMMPS_NS {

class FixGranlabHillHistory : public Fix {
 public:
  static constexpr int MAXSLOTS = 64;    // a 12 mm particle among 3 mm ones touches ~50
  static constexpr int SLOT = 5;    // tag, step, overlap x, y, z
  static constexpr int WIDTH = 1 + SLOT * MAXSLOTS;

  FixGranlabHillHistory(class LAMMPS *, int, char **);
  ~FixGranlabHillHistory() override;
  int setmask() override;
  void init() override;
  void setup_post_neighbor() override;
  void post_neighbor() override;
  void post_integrate() override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  double memory_usage() override;

  // the overlap of atom i with partner tag, or nullptr
  double *find(int i, double tag) const;
  // store the overlap of atom i with partner tag at this step
  void store(int i, double tag, double step, const double *xi);
  // drop the slots of owned atoms not touched at this step
  void purge(double step);
  void set_trigger(double distance) { trigger = distance; }

 private:
  double **slots;
  double **xbuild;
  double trigger;    // rebuild when a particle moved this far (0: LAMMPS's own check only)
};

}    // namespace LAMMPS_NS

#endif
