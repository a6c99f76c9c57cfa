/* granlab: the overlap guard of DESIGN 5 ("instability is detected, not
   hidden"). Every N steps it takes the largest particle-particle overlap as
   a fraction of the smaller radius from the pair style's own neighbour list
   (no extra neighbour build) and stops the run with an error naming the step
   when it exceeds the limit. Its vector: 1 the value at the last check,
   2 the largest value since the fix was defined. Per atom: 1 when the
   particle touched another particle or a granlab/body (plate, lid, surcharge,
   cone-rod, the container's own wall) at the last check, or (airborne M) at
   any check of the last M steps, so that a bed surface and the settling test
   can leave out particles in flight (DESIGN 5: splashes) and only those: a
   stone resting, or skipping, on the plate's top is at rest. */

#ifndef GRANLAB_FIX_GUARD_H
#define GRANLAB_FIX_GUARD_H

#include "fix.h"

namespace LAMMPS_NS {

class FixGranlabGuard : public Fix {
 public:
  FixGranlabGuard(class LAMMPS *, int, char **);
  ~FixGranlabGuard() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void end_of_step() override;
  double compute_vector(int) override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  double memory_usage() override;

 private:
  static constexpr double NEVER = -1e300;
  double limit;
  bigint airborne;           // steps a particle may go without a contact and still be at rest
  double *touching;
  double *touched_at;        // the step of its last contact
  double last, peak;
  void check();
};

}    // namespace LAMMPS_NS

#endif
