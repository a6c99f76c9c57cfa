/* granlab: the overlap guard of DESIGN 5 ("instability is detected, not
   hidden"). Every N steps it takes the largest particle-particle overlap as
   a fraction of the smaller radius from the pair style's own neighbour list
   (no extra neighbour build) and stops the run with an error naming the step
   when it exceeds the limit. Its vector: 1 the value at the last check,
   2 the largest value since the fix was defined. */

#ifndef GRANLAB_FIX_GUARD_H
#define GRANLAB_FIX_GUARD_H

#include "fix.h"

namespace LAMMPS_NS {

class FixGranlabGuard : public Fix {
 public:
  FixGranlabGuard(class LAMMPS *, int, char **);
  int setmask() override;
  void init() override;
  void setup(int) override;
  void end_of_step() override;
  double compute_vector(int) override;

 private:
  double limit;
  double last, peak;
  void check();
};

}    // namespace LAMMPS_NS

#endif
