/* granlab: contact history of pair granlab/hill (the wheel ships no
   fix_neigh_history.h). Between neighbour-list builds the effective
   tangential overlap of each listed pair (memo eq. 11) lives in an array
   aligned with the pair style's list, so a step needs no search. When the
   list is rebuilt, the touching pairs are first packed per particle (the
   partner's tag and the overlap, on both particles of an owned pair with
   opposite signs), migrate with their atoms, and are then looked up for the
   new list. The per-particle slots also go to restart files. An overlap not
   touched in a step is zero at the next (zeroed when the contact opens); with
   'bridges contact' a pair apart keeps its entry (overlap zero) while its
   bridge holds.

   It also forces a rebuild when a particle has moved half of
   (skin - moisture reach) since the last one: LAMMPS rebuilds at skin/2,
   which keeps only touching pairs in a size-based list, and the moisture
   term acts up to its reach beyond contact.

   With 'bridges contact' the list is the dry one (touching distance plus
   skin): a bridged pair that is no longer listed after a rebuild is "held"
   (owner atom, partner tag) and its moisture force is computed from the
   partner found by its tag, until the bridge ruptures; it goes back to the
   slots at the next rebuild (and to restart files). Each particle of a pair
   holds its own entry, so each rank forces its own atoms.

   At the end of every run the overlaps go to the slots: commands between
   runs (delete_atoms) may move atoms within the arrays. The list-aligned
   overlaps stay valid for a following 'run pre no' (no setup, the same
   list): they are packed only after a step has changed them. */

#ifndef GRANLAB_FIX_HILL_HISTORY_H
#define GRANLAB_FIX_HILL_HISTORY_H

#include "fix.h"

#include <cstdint>
#include <vector>

namespace LAMMPS_NS {

class FixGranlabHillHistory : public Fix {
 public:
  static constexpr int MAXSLOTS = 64;    // a 12 mm particle among 3 mm ones touches ~50
  static constexpr int SLOT = 4;         // partner tag, overlap x, y, z
  static constexpr int WIDTH = 1 + SLOT * MAXSLOTS;

  FixGranlabHillHistory(class LAMMPS *, int, char **);
  ~FixGranlabHillHistory() override;
  int setmask() override;
  void init() override;
  void setup_pre_exchange() override;
  void pre_exchange() override;
  void setup_post_neighbor() override;
  void post_neighbor() override;
  void post_integrate() override;
  void post_run() override;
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

  void set_list(class NeighList *l) { list = l; }
  // the pair style, which trims its list after each build before the overlaps are aligned
  void set_owner(class PairGranlabHill *p) { owner = p; }
  void set_trigger(double distance) { trigger = distance; }
  // the overlap of the jj-th neighbour of atom i in the pair list (3 doubles) and its touch flag,
  // for the pairs that can touch before the next build (jj < near_end(i), the first in i's list)
  double *overlap(int i, int jj) { return &aligned[3 * (first[i] + jj)]; }
  char &touched(int i, int jj) { return touch[first[i] + jj]; }
  // the same by list entry (slot(i, jj)), for contacts gathered into a batch
  int slot(int i, int jj) const { return first[i] + jj; }
  double *overlap_at(int s) { return &aligned[3 * s]; }
  char &touched_at(int s) { return touch[s]; }
  void changed() { dirty = true; }
  // bridged pairs outside the list: owner (local index) and partner tag; alive until ruptured
  struct Held {
    int i;
    tagint partner;
    bool alive;
  };
  std::vector<Held> held;
  void hold_unlisted(bool on) { hold = on; }

 private:
  class NeighList *list;
  class PairGranlabHill *owner;
  double **slots;
  double **xbuild;
  double trigger;          // rebuild when a particle moved this far (0: LAMMPS's own check only)
  double *aligned;         // 3 per list entry that can touch
  char *touch;             // 1 per list entry that can touch
  int *first;              // per atom: index of its first list entry
  bigint naligned, maxaligned;
  int maxfirst;
  bool mapped;             // aligned holds the current list's overlaps
  bool dirty;              // aligned has overlaps the slots do not hold yet
  bool hold;               // keep unlisted bridged pairs ('bridges contact' with a dry list)
  std::vector<uint64_t> listed;    // per owned atom: its slots that found a listed pair
  int near_end(int i) const;
  void pack_slots();
  void add(int i, double tag, const double *xi, double sign);
  int find(int i, double tag) const;       // slot index of tag in i's slots, -1 if none
  const double *overlap_in(int i, int k) const { return &slots[i][1 + SLOT * k + 1]; }
  void ensure_packed();
};

}    // namespace LAMMPS_NS

#endif
