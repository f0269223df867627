// The model: what the user specified, validated once, in SI units. Nothing here changes during a
// run (the changing state lives in grains.h / world.h). User files speak mm, g and degrees; the
// key registry in scene.cpp converts once, at load time.
#pragma once

#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ss {

// One clear message naming the file, the key and the value.
// what() is one line: "FILE: [section] key = value: message" when key ("section.key") is given,
// "FILE: message" otherwise, and "FILE:LINE:COLUMN: message" from the location constructor.
struct SceneError : std::runtime_error {
  std::string file, key, value;
  int line = 0, column = 0;              // 1-based source position when known (syntax errors)
  SceneError(std::string file_, std::string key_, std::string value_, const std::string& what);
  SceneError(std::string file_, int line_, int column_, const std::string& what);
};

struct GrainParams {
  double diameter_m = 0.5e-3;     // mean grain diameter d
  double polydispersity = 0.2;    // diameters uniform in [(1-p) d, (1+p) d]
  double density_kg_m3 = 1270.0;  // a disk of thickness d: areal density rho * d
};

struct BedParams {
  double length_m = 0.1;                 // length of the bed (x from 0 to length)
  double thickness_m = 8.4e-3;           // target thickness h0 above the floor grains' tops
  double floor_diameter_ratio = 1.5;     // floor monolayer grain diameter / d
  int seed = 1;                          // RNG seed for diameters and deposition
  double rest_speed_m_s = 1e-4;          // settled when every grain is slower than this ...
  double settle_min_time_s = 0.05;       // ... and at least this long has been simulated
  double settle_max_time_s = 2.0;        // give up (error) after this long
  double settle_friction = -1.0;         // Coulomb mu while settling (the packing); -1 = contact.friction
  std::string cache_dir;                 // where settled beds are cached ("" = default)
};

// Which velocity the dashpots see. half_step: v(n+1/2) of velocity Verlet, as LAMMPS's fix
// nve/sphere + gran/hooke/history (our trajectories match LAMMPS's; the restitution error is first
// order in dt: -4.2 % at e_n = 0.1 and t_c/50). predicted: v(n+1/2) + (dt/2) a(n), an estimate of
// v(n+1) that makes the error second order (-0.16 % there); springs still integrate v(n+1/2).
enum class DashpotVelocity { HalfStep, Predicted };

struct ContactParams {
  std::string law = "cundall_strack";    // name of the contact-law plug-in
  double kn_N_per_m = 1000.0;            // normal spring stiffness k_N
  double kt_over_kn = 1.0 / 3.0;         // tangential stiffness ratio k_T / k_N
  double restitution = 0.5;              // normal restitution e_n for a pair (sets the dashpot)
  double gamma_n_per_s = 0.0;            // if > 0: LAMMPS damping eta_n = gamma_n m_eff instead of e_n
  double tangential_damping_ratio = 0.5; // eta_t / eta_n (LAMMPS gran/hooke: 1/2)
  double friction = 0.8;                 // Coulomb coefficient mu (grain-grain, grain-floor)
  double rolling_friction = 0.0;         // rolling resistance mu_r (an addition; 0 = none)
  DashpotVelocity dashpot_velocity = DashpotVelocity::HalfStep;
  // The keys a law declares without a field above (physics/laws/contact_law.h), by key name, as
  // set by the scene; law_value() gives a key's default when it is not here.
  std::map<std::string, double, std::less<>> values;
};

enum class SliderMode { Free, RotationLocked, Fixed, YLocked };

// The scene's name of a mode ("free", "rotation_locked", "fixed", "y_locked").
std::string slider_mode_name(SliderMode m);

struct SliderParams {
  bool enabled = false;                  // a scene without [slider] is a bed only
  double length_m = 48e-3;               // bottom plate length l
  double mass_kg = 0.15e-3;              // slider mass m (2D)
  double front_angle_deg = 45.0;         // spatula angle alpha from the horizontal
  double front_length_over_l = 0.25;     // spatula length / l
  double rear_angle_deg = 45.0;          // rear plate angle from the horizontal
  double rear_length_over_l = 0.25;      // rear plate length / l
  double disk_diameter_ratio = 1.2;      // slider disk diameter / d
  double disk_spacing_ratio = 1.0;       // centre spacing / disk diameter (1 = touching)
  double friction = 0.8;                 // slider-grain Coulomb coefficient
  double com_dx_m = 0.0;                 // centre-of-mass offset from the plate middle (+ = front)
  double inertia_scale = 1.0;            // moment of inertia / the geometric one
  double push_dx_m = 0.0;                // push point, from the middle of the bottom plate
  double push_dy_m = 0.0;
  double drop_height_m = 0.0;            // start this high above the surface
  double start_x_m = 0.0;                // plate middle at the start (0 = automatic, near x = 0)
  double fixed_depth_m = 0.0;            // mode fixed: bottom this far below the surface
  bool lid = false;                      // an addition: keeps grains from climbing into the boat
  SliderMode mode = SliderMode::Free;
};

struct DriveParams {
  double speed_m_s = 40e-3;              // speed v of the virtual point
  double spring_N_per_m = 10.0;          // drive spring stiffness k
};

struct RunParams {
  double distance_m = 0.1;               // track length travelled by the virtual point
  double dt_over_tc = 0.05;              // dt as a fraction of the smallest pair's t_c
  double heap_speed_fraction = 0.625;    // heap: grains faster than this fraction of v
  double signal_every_m = 0.25e-3;       // one signals.csv row per this much travel
  double rest_time_s = 0.05;             // the slider rests at least this long (then until at rest) before the drive
  double max_overlap_fraction = 0.2;     // blow-up guard: overlap / d beyond this stops the run
  int threads = 1;                       // force loop and integration threads
  bool energy_balance = false;           // keep the energy account (physics/analysis/energy.h) in summary.json
};

// Kicks (the paper's way of measuring the response in the stable regime): a brief downward force
// on the spatula tip, at given distances of the drive. The start of the drive is analysed as a
// response too, with or without kicks.
struct KickParams {
  std::vector<double> at_m;              // drive distances of the kicks (virtual point's travel)
  double force_over_mg = 1.0;            // the downward force on the spatula tip / (m g)
  double duration_s = 0.02;              // how long each kick pushes
};

struct WindowParams {
  double ahead_m = 20e-3;                // integrate grains this far ahead of the slider front
  double behind_m = 30e-3;               // ... and this far behind its rear
  bool enabled = true;                   // false: integrate the whole bed (reference runs)
};

struct OutputParams {
  double frames_every_m = 0.0;           // 0 = no frames
  std::vector<std::string> layers = {"grains", "slider", "forces", "overlay"};
  int width_px = 1280;
  int height_px = 720;
  double view_width_m = 0.1;             // camera window width (follows the slider)
  bool video = false;
  double fps = 30.0;
  double recording_every_m = 0.0;        // 0 = no recording
  std::string gl = "osmesa";             // OpenGL backend of the frames: "osmesa" | "egl"
  // the camera: follows the slider, shifted by view_dx_m; its bottom view_dy_m above half a grain
  // below the lowest grain, or with view_fit the bed and the slider fill the height
  double view_dx_m = 0.0;
  double view_dy_m = 0.0;
  bool view_fit = false;
  // pictures: the force chains' width scale (0 = chosen on the first frame, then kept), the
  // smallest force drawn, the speed at the top of the colour map (0 = the drive speed) and the map
  double force_scale_N_per_px = 0.0;
  double force_threshold_N = 0.0;
  double speed_max_m_s = 0.0;
  std::string colour_map = "viridis";
  bool force_profile = false;            // write slider_force_profile.csv (the mean force on each slider disk)
  double force_profile_from_m = 0.0;     // ... averaged from this drive distance on
  bool flow_background = false;          // streamlines: paint the flow direction under black lines
  double streamline_spacing_m = 0.0;     // streamlines: distance between lines (0 = 2 grain diameters)
};

struct Scene {
  std::string path;                      // file it came from ("" for built-in defaults)
  std::string name;                      // [scene] name, or the file stem
  GrainParams grains;
  BedParams bed;
  ContactParams contact;
  SliderParams slider;
  DriveParams drive;
  RunParams run;
  KickParams kick;
  WindowParams window;
  OutputParams output;

  // 2D pressure P = m g / (l d) with the slider width equal to the mean grain diameter.
  double pressure_Pa() const;
};

// Loads a TOML scene, applies overrides ("section.key=value", as from --set), validates, and
// returns the model in SI. Throws SceneError naming file, key and value on any problem.
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides = {});
// The same from a TOML string (tests, sweeps). `origin` names it in messages.
Scene parse_scene(const std::string& toml_text, const std::string& origin,
                  const std::vector<std::string>& overrides = {});

// The documented key table: section.key, unit, default (in file units), description.
struct SceneKeyDoc {
  std::string key, unit, default_value, description;
  std::string valid;                     // accepted values, e.g. "> 0", "[0, 1)", "one of \"free\", ..."
};
std::vector<SceneKeyDoc> scene_key_docs();

}  // namespace ss
