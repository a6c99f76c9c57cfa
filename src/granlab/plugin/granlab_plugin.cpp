/* granlab plugin entry point. The wheel ships no lammpsplugin.h, so the
   documented plugin struct (LAMMPS Developer guide, "Writing plugins") is
   declared here. GRANLAB_LAMMPS_VERSION is passed by granlab's build. */

#include "fix_granlab_body.h"
#include "fix_granlab_guard.h"

using namespace LAMMPS_NS;

extern "C" {
typedef void *(lammpsplugin_factory1)(void *);
typedef void *(lammpsplugin_factory2)(void *, int, char **);
typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    lammpsplugin_factory1 *v1;
    lammpsplugin_factory2 *v2;
  } creator;
  void *handle;
} lammpsplugin_t;
typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);
void lammpsplugin_init(void *, void *, void *);
}

static Fix *body_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixGranlabBody(lmp, argc, argv);
}

static Fix *guard_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixGranlabGuard(lmp, argc, argv);
}

static void register_fix(void *lmp, void *handle, void *regfunc, const char *name, const char *info,
                         lammpsplugin_factory2 *creator)
{
  lammpsplugin_t plugin;
  plugin.version = GRANLAB_LAMMPS_VERSION;
  plugin.style = "fix";
  plugin.name = name;
  plugin.info = info;
  plugin.author = "granlab developers";
  plugin.creator.v2 = creator;
  plugin.handle = handle;
  (*(lammpsplugin_regfunc) regfunc)(&plugin, lmp);
}

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  register_fix(lmp, handle, regfunc, "granlab/body",
               "granlab rigid body with mass moving vertically (lid, plate, surcharge, cone-rod)",
               (lammpsplugin_factory2 *) &body_creator);
  register_fix(lmp, handle, regfunc, "granlab/guard", "granlab particle overlap guard",
               (lammpsplugin_factory2 *) &guard_creator);
}
