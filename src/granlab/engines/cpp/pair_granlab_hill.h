/* granlab: pair style granlab/hill, the report's full contact law (DESIGN 2;
   memo in report Appendix D, eqs. 9-12; report eqs. 7-8): Hertz normal force
   with Tsuji damping (alpha given directly), Mindlin tangential force with the
   memo's effective tangential overlap, and the moisture attraction inside the
   law, so that the Coulomb limit is mu times the net normal force after it.

   pair_style granlab/hill [moisture none | exponential Fmax Rm Scr
                                       | suction tau | bridge V theta gamma]
                           [coulomb signed | absolute | elastic]
                           [tangential memo | incremental | demp]
   pair_coeff I J E_eff G_eff alpha mu

   E_eff, G_eff are the pair's effective moduli (memo eq. 15), computed by
   granlab. Requires newton off and comm_modify vel yes. The tangential
   history lives in fix granlab/hill/history (created here; it migrates with
   the atoms and is written to restart files). */

#ifndef GRANLAB_PAIR_HILL_H
#define GRANLAB_PAIR_HILL_H

#include "pair.h"

#include <array>
#include <vector>

namespace granlab {
struct ContactBatch;
}

namespace LAMMPS_NS {

class PairGranlabHill : public Pair {
 public:
  enum Moisture { NONE = 0, EXPONENTIAL, SUCTION, BRIDGE };

  PairGranlabHill(class LAMMPS *);
  ~PairGranlabHill() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void init_list(int, class NeighList *) override;
  double single(int, int, int, int, double, double, double, double &) override;

  // attraction of a pair at half surface gap s (< 0: overlap), radii ri, rj (DESIGN 2)
  double moisture_force(double s, double ri, double rj) const;
  // largest full surface gap at which a pair of radii up to ri, rj still attracts
  double moisture_reach(double ri, double rj) const;
  // after each list build: drop the listed pairs that cannot come within reach before the next
  // build, and put first in each atom's list those that can touch before it (near_end)
  void trim_list();
  // atom i's listed pairs [0, near_end(i)) can touch before the next build; the rest only attract
  int near_end(int i) const { return nnear[i]; }

  // the same moisture between a particle of radius r and a rigid body (fix granlab/body 'moisture
  // pair'): rbody is the body's radius of curvature there, 0 for a face (memo eq. 17: a wall)
  bool moist() const { return moisture != NONE; }
  bool bridges_held() const { return bridge_on_contact; }      // attract once touched, to rupture
  bool coulomb_on_elastic() const { return coulomb_absolute == 2; }
  double body_moisture_force(double s, double r, double rbody) const;
  double body_moisture_reach(double r) const { return moisture_reach(r, r); }

 protected:
  int moisture;
  int coulomb_absolute;                 // 0: mu max(Fn, 0) (memo); 1: mu |Fn| (LAMMPS granular);
  int tangential;                       // granlab_tangential.h: memo (default), incremental, demp
  double arm_shift;                     // velocity arms R - arm_shift delta: 0.5 (memo eq. 1), 0 (LAMMPS granular)
  bool bridge_on_contact;               // moisture acts once a pair has touched, until rupture (PFC3D, report 9.5.1)
                                        // 2: mu max(Fn + Fm, 0) (friction blind to moisture)
  double fmax, rm, scr;                 // exponential form (PFC macros, memo eq. 10)
  double tau;                           // suction (Models II/III): Fmax = tau pi R0^2
  double volume, theta, gamma;          // liquid bridge (Model I, report eqs. 9-12)
  double **e_eff, **g_eff, **alpha, **mu;
  double **shear_ratio;                 // sqrt(kt / kn) = sqrt(6 G_eff / E_eff): gt from gn
  double maxrad;
  std::vector<double> typerad;          // largest radius per atom type
  bool size_list;                       // one atom type: size-based neighbour list
  double contact_skin;                  // a pair farther apart than touching + this at a build cannot touch before the next
  std::vector<int> nnear;               // per atom: its listed pairs that can touch come first, this many
  std::vector<int> far_scratch;         // trim_list's buffer
  class FixGranlabHillHistory *history;
  void allocate();
  double bridge_force(double s, double r) const;
  void compute_held(bool update_history);
  struct Reach {    // pairs attract while apart by less than share (Ri + Rj) + fixed
    double share, fixed;
    double limit(double radsum) const { return radsum + share * radsum + fixed; }
  };
  Reach reach_rule() const;
  // each owned and ghost atom's data for this step packed in one record, so that a listed
  // partner costs one cache line in the sort (position, radius) and one in the gather (the rest)
  struct alignas(32) Place {
    double x, y, z, radius;
  };
  struct alignas(64) Motion {
    double vx, vy, vz, wx, wy, wz, mass;
    int type;
  };
  std::vector<Place> places;
  std::vector<Motion> motions;
  void pack_atoms();
  template <bool MOIST> void sort_pairs(bool update_history);
  void add_contact(int i, int j, int jj, double dx, double dy, double dz, double rsq);
  void flush_contacts(bool update_history);
  granlab::ContactBatch *batch;    // touching pairs gathered for the contact law (granlab_contact_batch.h)
  struct TouchingPairs {    // one atom's touching pairs: list index and separation, from sort_pairs()
    std::vector<int> jj, j;
    std::vector<double> dx, dy, dz, rsq;
    void make_room(int more);
  } touching;
  std::vector<std::array<double, 5>> coeffs;    // per pair of types: E_eff, G_eff, alpha, sqrt(kt/kn), mu
  // the pairs apart within the moisture reach, attracted a chunk at a time once at least
  // APART_CHUNK are gathered (vectorised for suction; a chunk stays in the first-level cache);
  // pull = Fm / r
  static constexpr int APART_CHUNK = 256;
  struct ApartPairs {
    int n = 0;
    std::vector<int> i, j, jj;
    std::vector<double> dx, dy, dz, rsq, radsum, pull;
    void make_room(int more);
  } apart;
  bool simd;                    // AVX2 and FMA: suction_pull_avx2 (GRANLAB_SCALAR=1: scalar)
  bool simd_contacts;           // AVX2: the contact batch four at a time (GRANLAB_SCALAR=1: one)
  void attract_apart(bool update_history);
  void suction_pull_avx2();
};

}    // namespace LAMMPS_NS

#endif
