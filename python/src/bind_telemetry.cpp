// Bindings of the telemetry part: relalt.TelemetryBuffer and relalt.TelemetryState.
#include <sstream>

#include "common.hpp"
#include "relalt/telemetry.hpp"

namespace relalt::bind {

namespace {

Eigen::Vector4d wxyz(const Eigen::Quaterniond& q) { return Eigen::Vector4d(q.w(), q.x(), q.y(), q.z()); }

TelemetryOptions make_options(py::handle latency, py::handle max_gap) {
  TelemetryOptions o;
  o.latency = finite_scalar(latency, "latency");
  o.max_gap = finite_scalar(max_gap, "max_gap");
  if (!(o.max_gap > 0)) throw py::value_error("max_gap must be > 0");
  return o;
}

TelemetrySample make_sample(py::handle t, py::handle quaternion, py::handle euler, py::handle az,
                            py::handle el, py::handle position, py::handle altitude) {
  if (quaternion.is_none() == euler.is_none())
    throw py::value_error("give exactly one of quaternion=(w, x, y, z) or euler=(roll, pitch, yaw)");
  const double tt = finite_scalar(t, "t");
  const Vec3 p = vec3(position, "position_ned");
  const double a = finite_scalar(az, "azimuth"), e = finite_scalar(el, "elevation");
  const double alt = altitude.is_none() ? std::numeric_limits<double>::quiet_NaN()
                                        : finite_scalar(altitude, "altitude");
  TelemetrySample s;
  if (!euler.is_none()) {
    const Vec3 r = vec3(euler, "euler");
    s = TelemetrySample::from_euler(tt, r.x(), r.y(), r.z(), a, e, p, alt);
  } else {
    const DArray q = as_array(quaternion, "quaternion");
    check_shape(q, "quaternion", {4});
    check_finite(q, "quaternion");
    const double* d = q.data();
    if (!(std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + d[3] * d[3]) > 1e-12))
      throw py::value_error("quaternion (w, x, y, z) must be non-zero");
    s.t = tt;
    s.q_vb = Eigen::Quaterniond(d[0], d[1], d[2], d[3]);
    s.azimuth = a;
    s.elevation = e;
    s.p_ned = p;
    s.altitude = alt;
  }
  return s;
}

}  // namespace

void bind_telemetry(py::module_& m) {
  py::class_<TelemetryState>(m, "TelemetryState",
                             "Telemetry interpolated at one instant (TelemetryBuffer.at / at_frame). "
                             "Numbers are NaN unless status is Status.ok.")
      .def_readonly("status", &TelemetryState::status,
                    "ok, stale_telemetry (outside the buffer), telemetry_gap (bracketing samples too far apart)")
      .def_property_readonly("ok", [](const TelemetryState& s) { return s.status == Status::ok; }, "status == Status.ok")
      .def_readonly("t", &TelemetryState::t, "the instant [s] (the capture time for at_frame)")
      .def_property_readonly("quaternion", [](const TelemetryState& s) { return wxyz(s.q_vb); },
                             "q_vb (w, x, y, z): Hamilton, body → NED")
      .def_property_readonly("euler", &TelemetryState::euler, "(roll, pitch, yaw) [rad], 3-2-1")
      .def_readonly("azimuth", &TelemetryState::azimuth, "gimbal azimuth [rad]")
      .def_readonly("elevation", &TelemetryState::elevation, "gimbal elevation [rad] (+pi/2 = nadir)")
      .def_property_readonly("position_ned", [](const TelemetryState& s) { return Vec3(s.p_ned); }, "(3,) [m]")
      .def_readonly("altitude", &TelemetryState::altitude, "absolute altitude [m, up]; NaN when not available")
      .def_property_readonly("C_bv", &TelemetryState::C_bv, "NED → body rotation (3, 3)")
      .def_property_readonly("C_gb", &TelemetryState::C_gb, "body → gimbal rotation (3, 3)")
      .def("C_cv", [](const TelemetryState& s, const std::string& mount) { return s.C_cv(parse_mount(mount)); },
           py::arg("mount") = "opencv", "NED → camera rotation C_cg·C_gb·C_bv (3, 3), for relalt.estimate")
      .def("__repr__", [](const TelemetryState& s) {
        std::ostringstream os;
        os << "TelemetryState(status=" << to_string(s.status) << ", t=" << s.t << ")";
        return os.str();
      });

  py::class_<TelemetryBuffer>(
      m, "TelemetryBuffer",
      "Fixed-capacity ring buffer of time-stamped telemetry (attitude, gimbal azimuth/elevation, "
      "position NED, optional absolute altitude), queried at a frame's capture time minus the camera "
      "latency: slerp on the attitude, linear on the rest (azimuth the short way across ±pi).\n\n"
      "Time stamps must increase. A full buffer drops its oldest sample. Queries outside the buffer "
      "give Status.stale_telemetry, across a gap longer than max_gap Status.telemetry_gap; they do "
      "not raise.")
      .def(py::init([](typed::Integer capacity, typed::Float latency, typed::Float max_gap) {
             if (!py::isinstance<py::int_>(capacity) || py::isinstance<py::bool_>(capacity))
               throw py::type_error("capacity must be an int");
             const long long c = capacity.cast<long long>();
             if (c < 2) throw py::value_error("capacity must be >= 2");
             return TelemetryBuffer(static_cast<std::size_t>(c), make_options(latency, max_gap));
           }),
           py::arg("capacity") = 512, py::kw_only(), py::arg("latency") = 0.0, py::arg("max_gap") = 0.5)
      .def("push", [](TelemetryBuffer& b, typed::Float t, typed::OptArrayLike q, typed::OptArrayLike eu,
                      typed::Float az, typed::Float el,
                      typed::ArrayLike p, typed::OptFloat alt) {
        const TelemetrySample s = make_sample(t, q, eu, az, el, p, alt);
        const Status st = b.push(s);
        if (st == Status::bad_time) {
          std::ostringstream os;
          os.precision(17);
          os << "t must be later than the newest sample (" << b.newest_time() << "), got " << s.t;
          throw py::value_error(os.str());
        }
        if (st != Status::ok) raise_status(st, "push");
      }, py::arg("t"), py::kw_only(), py::arg("quaternion") = py::none(), py::arg("euler") = py::none(),
      py::arg("azimuth") = 0.0, py::arg("elevation") = 0.0, py::arg("position_ned") = py::make_tuple(0, 0, 0),
      py::arg("altitude") = py::none(),
      "Append a sample at time t [s]: the attitude as quaternion=(w, x, y, z) (Hamilton, body → NED, "
      "as PX4) or euler=(roll, pitch, yaw) [rad]; gimbal azimuth/elevation [rad]; position_ned (3,) [m]; "
      "altitude [m, up] or None. ValueError unless t is later than the newest sample.")
      .def("at", [](const TelemetryBuffer& b, typed::Float t) { return b.at(finite_scalar(t, "t")); }, py::arg("t"),
           "Telemetry interpolated at time t [s].")
      .def("at_frame",
           [](const TelemetryBuffer& b, typed::Float t) { return b.at_frame(finite_scalar(t, "frame_time")); },
           py::arg("frame_time"), "Telemetry at a frame's capture time: at(frame_time − latency).")
      .def("clear", &TelemetryBuffer::clear, "Drop every sample.")
      .def("__len__", &TelemetryBuffer::size, "number of samples held")
      .def_property_readonly("capacity", &TelemetryBuffer::capacity, "samples the ring holds before dropping the oldest")
      .def_property_readonly("oldest_time", &TelemetryBuffer::oldest_time, "[s]; NaN when empty")
      .def_property_readonly("newest_time", &TelemetryBuffer::newest_time, "[s]; NaN when empty")
      .def_property("latency", [](const TelemetryBuffer& b) { return b.options().latency; },
                    [](TelemetryBuffer& b, typed::Float v) {
                      TelemetryOptions o = b.options();
                      o.latency = finite_scalar(v, "latency");
                      b.set_options(o);
                    }, "camera latency [s]: a frame stamped t was captured at t − latency")
      .def_property("max_gap", [](const TelemetryBuffer& b) { return b.options().max_gap; },
                    [](TelemetryBuffer& b, typed::Float v) {
                      TelemetryOptions o = b.options();
                      o.max_gap = finite_scalar(v, "max_gap");
                      if (!(o.max_gap > 0)) throw py::value_error("max_gap must be > 0");
                      b.set_options(o);
                    }, "largest allowed spacing [s] of the two samples bracketing a query")
      .def("__repr__", [](const TelemetryBuffer& b) {
        std::ostringstream os;
        os << "TelemetryBuffer(size=" << b.size() << ", capacity=" << b.capacity()
           << ", latency=" << b.options().latency << ", max_gap=" << b.options().max_gap << ")";
        return os.str();
      });

  m.def("quaternion_from_euler", [](typed::Float r, typed::Float p, typed::Float y) {
    return wxyz(quaternion_from_euler(finite_scalar(r, "roll"), finite_scalar(p, "pitch"), finite_scalar(y, "yaw")));
  }, py::arg("roll"), py::arg("pitch"), py::arg("yaw"),
  "q_vb (w, x, y, z) = q_z(yaw)·q_y(pitch)·q_x(roll): the Hamilton body → NED quaternion of 3-2-1 "
  "Euler angles [rad] (body_from_ned_quaternion(*q) == body_from_ned(roll, pitch, yaw)).");
}

}  // namespace relalt::bind
