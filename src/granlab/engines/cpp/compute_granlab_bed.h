/* granlab: the bed's monitors (report 4.2.1; DESIGN 3 and 5) in one pass over the particles,
   instead of a dozen atom-style variables and their reductions each history row.

   compute ID group granlab/bed monitors zcap Z wall RC surface RS band B passes P contacts FIX prev FIX
     global vector (1-based, as c_ID[k]): 1 particles in the bed (centre below zcap), 2 sum of their
     heights, 3 of their vertical velocities, 4 the highest centre, 5 particles at rest on
     something (FIX's per-atom contact flag, the cylinder wall of radius RC, the base), 6 volume of
     those not at rest, 7 of all, 8 sum of the resting bed particles' change of height since the
     prev FIX (store/state z vz), 9 of their vertical velocity, 10 sum of mass x height, 11 the
     bed surface under a disc of radius RS (the highest point of a resting particle below it),
     12 ... 11 + P the surface search's passes (each also counts the particles in flight lower
     than the band B above the last): the global scalar is the last pass, the bed's surface.
   compute ID group granlab/bed below VAR
     global scalar: the volume of the particles whose centre is below the equal-style VAR.

   Each value is the sum (or maximum) in the order and arithmetic of LAMMPS's compute reduce over
   the atom-style variable it replaces (templates/base.lmp.j2 before this compute), one
   MPI_Allreduce per value, so the values are those of the variables to the last bit. */

#ifndef GRANLAB_COMPUTE_BED_H
#define GRANLAB_COMPUTE_BED_H

#include "compute.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

class ComputeGranlabBed : public Compute {
 public:
  ComputeGranlabBed(class LAMMPS *, int, char **);
  ~ComputeGranlabBed() override;
  void init() override;
  double compute_scalar() override;
  void compute_vector() override;

  // positions in the global vector (0-based)
  enum { NBED, SUMZ, SUMVZ, ZMAX, NREST, VOLFLYING, VOLALL, SUMDZREST, SUMDVZREST, SUMMZ, SURFACE_REST, NFIXED };

 private:
  bool below_mode;
  double zcap, wall_radius, surface_radius, band;
  int passes;
  std::string contacts_fix, prev_fix, zref_var;
  double *values;
  std::vector<double> cap, resting;    // per local atom: its top below the disc (0 if not), at rest
  void monitors();
  double volume_below();
  class Fix *fix_named(const std::string &id, bool array) const;
  double reduced_sum(double local) const;
  double reduced_max(double local) const;
};

}    // namespace LAMMPS_NS

#endif
