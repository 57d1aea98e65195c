// Oracle for schuler's WGS84 normal gravity: prints GeographicLib's NormalGravity::WGS84() on a
// grid of latitudes x heights plus seeded random points, as CSV on stdout.
//
// Columns:
//   lat_deg, lat_rad, h            geodetic latitude (deg, and rad = deg*pi/180), height (m)
//   gn, gd                         normal gravity (gravitation + centrifugal) in NED, m/s^2:
//                                  gn = GeographicLib gammay (northerly), gd = -gammaz (gammaz is
//                                  upward), so gd > 0 (down positive)
//   u                              normal potential U = V0 + Phi, m^2/s^2 (GeographicLib sign:
//                                  positive, U0 = 62636851.7 on the ellipsoid)
//   x, y, z                        ECEF position of (lat, lon = 0, h) from Geocentric::WGS84(), m
//   gx, gy, gz                     normal gravitation only (no centrifugal), ECEF, m/s^2,
//                                  from NormalGravity::V0(x, y, z)
//   gs                             Somigliana surface gravity SurfaceGravity(lat), m/s^2
// Build and run: see gravity_normal.sh.
#include <GeographicLib/Constants.hpp>
#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/Math.hpp>
#include <GeographicLib/NormalGravity.hpp>
#include <cstdio>
#include <random>
#include <vector>

using namespace GeographicLib;

static void row(double lat_deg, double h) {
  const NormalGravity& grav = NormalGravity::WGS84();
  const Geocentric& geo = Geocentric::WGS84();
  double gy, gz;
  double u = grav.Gravity(lat_deg, h, gy, gz);
  double x, y, z;
  geo.Forward(lat_deg, 0.0, h, x, y, z);
  double gx_, gy_, gz_;
  grav.V0(x, y, z, gx_, gy_, gz_);
  double gs = grav.SurfaceGravity(lat_deg);
  std::printf("%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
              lat_deg, lat_deg * Math::degree(), h, gy, -gz, u, x, y, z, gx_, gy_, gz_, gs);
}

int main() {
  std::printf("# GeographicLib %s NormalGravity::WGS84() (a=%.17g, 1/f=%.17g, GM=%.17g, omega=%.17g)\n",
              GEOGRAPHICLIB_VERSION_STRING, Constants::WGS84_a(), 1 / Constants::WGS84_f(),
              Constants::WGS84_GM(), Constants::WGS84_omega());
  std::printf("# gamma_e=%.17g gamma_p=%.17g J2=%.17g U0=%.17g\n",
              NormalGravity::WGS84().EquatorialGravity(), NormalGravity::WGS84().PolarGravity(),
              NormalGravity::WGS84().DynamicalFormFactor(2), NormalGravity::WGS84().SurfacePotential());
  std::printf("lat_deg,lat_rad,h,gn,gd,u,x,y,z,gx,gy,gz,gs\n");
  const std::vector<double> lats = {-90, -89.9999999, -60, -45, -30, -1e-7, 0, 1e-7, 15, 30, 45, 60, 75, 89.9999999, 90};
  const std::vector<double> hs = {-1000, 0, 1000, 10000, 50000, 100000};
  for (double lat : lats)
    for (double h : hs) row(lat, h);
  // Deep points (analytic continuation below the ellipsoid, E/u up to ~0.6): exercise the
  // closed-form branch of q(u), q'(u) that is used for (E/u)^2 >= 0.1.
  for (double lat : {-90.0, -40.0, 0.0, 20.0, 67.0, 90.0})
    for (double h : {-3e6, -5e6, -5.7e6}) row(lat, h);
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> ulat(-90.0, 90.0), uh(-1000.0, 100000.0);
  for (int i = 0; i < 200; ++i) {
    double lat = ulat(rng), h = uh(rng);
    row(lat, h);
  }
  return 0;
}
