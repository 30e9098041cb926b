#include "app/lab/record.h"

namespace armlab::sim {

void Sample::Resize(int n) {
  for (Eigen::VectorXd* v :
       {&q_d, &qd_d, &q, &qd, &e, &tau, &r, &rho, &rho_hat, &rho_lumped, &f_hat, &f, &f_nominal}) {
    v->setZero(n);
  }
}

double Channel::Value(const Sample& s) const {
  if (joints) return (s.*joints)[joint];
  if (vec3) return (s.*vec3)[axis];
  if (quat) {
    const Eigen::Quaterniond& q = s.*quat;
    return axis == 0 ? q.w() : axis == 1 ? q.x() : axis == 2 ? q.y() : q.z();
  }
  if (scalar) return s.*scalar;
  if (flag) return s.*flag ? 1.0 : 0.0;
  return 0.0;
}

int FindChannel(const std::vector<Channel>& channels, const ChannelRef& ref) {
  for (size_t i = 0; i < channels.size(); ++i) {
    const Channel& c = channels[i];
    if (c.key != ref.key) continue;
    const int index = c.joint >= 0 ? c.joint : c.axis;
    if (index == ref.index) return static_cast<int>(i);
  }
  return -1;
}

void FillRow(const std::vector<Channel>& channels, const Sample& s, double* out) {
  for (size_t c = 0; c < channels.size(); ++c) out[c] = channels[c].Value(s);
}

std::vector<Channel> RecordChannels(int n) {
  std::vector<Channel> out;
  auto scalar = [&](const char* name, const char* key, const char* unit, const double Sample::*m,
                    bool scope) {
    Channel c;
    c.name = name;
    c.key = key;
    c.unit = unit;
    c.scalar = m;
    c.scope = scope;
    out.push_back(c);
  };
  // Joint block: prefix_<j>_<suffix>, e.g. q_d_1_rad.
  auto block = [&](const char* key, const char* suffix, const char* unit,
                   const Eigen::VectorXd Sample::*m, bool scope) {
    for (int j = 0; j < n; ++j) {
      Channel c;
      c.name = std::string(key) + "_" + std::to_string(j + 1) + suffix;
      c.key = key;
      c.unit = unit;
      c.joint = j;
      c.joints = m;
      c.scope = scope;
      out.push_back(c);
    }
  };
  auto xyz = [&](const char* key, const char* const names[3], const char* unit,
                 const Eigen::Vector3d Sample::*m, bool scope) {
    for (int a = 0; a < 3; ++a) {
      Channel c;
      c.name = names[a];
      c.key = key;
      c.unit = unit;
      c.axis = a;
      c.vec3 = m;
      c.scope = scope;
      out.push_back(c);
    }
  };
  auto wxyz = [&](const char* key, const char* const names[4],
                  const Eigen::Quaterniond Sample::*m) {
    for (int a = 0; a < 4; ++a) {
      Channel c;
      c.name = names[a];
      c.key = key;
      c.axis = a;
      c.quat = m;
      c.scope = false;
      out.push_back(c);
    }
  };
  static const char* const kPd[3] = {"x_d_m", "y_d_m", "z_d_m"};
  static const char* const kP[3] = {"x_m", "y_m", "z_m"};
  static const char* const kEp[3] = {"e_x_m", "e_y_m", "e_z_m"};
  static const char* const kF[3] = {"f_ext_x_N", "f_ext_y_N", "f_ext_z_N"};
  static const char* const kM[3] = {"m_ext_x_Nm", "m_ext_y_Nm", "m_ext_z_Nm"};
  static const char* const kFl[3] = {"f_ext_link_x_N", "f_ext_link_y_N", "f_ext_link_z_N"};
  static const char* const kPl[3] = {"p_ext_link_x_m", "p_ext_link_y_m", "p_ext_link_z_m"};
  static const char* const kQd[4] = {"qw_d", "qx_d", "qy_d", "qz_d"};
  static const char* const kQ[4] = {"qw", "qx", "qy", "qz"};
  // `time` first (seconds), as PlotJuggler and pandas expect.
  scalar("time", "t", "s", &Sample::t, false);
  block("q_d", "_rad", "rad", &Sample::q_d, true);
  block("q", "_rad", "rad", &Sample::q, true);
  block("qd_d", "_rad_s", "rad/s", &Sample::qd_d, false);
  block("qd", "_rad_s", "rad/s", &Sample::qd, true);
  block("e", "_rad", "rad", &Sample::e, true);
  xyz("p_d", kPd, "m", &Sample::p_d, false);
  xyz("p", kP, "m", &Sample::p, false);
  wxyz("R_d", kQd, &Sample::R_d);
  wxyz("R", kQ, &Sample::R);
  xyz("e_p", kEp, "m", &Sample::e_p, true);
  scalar("e_rot_rad", "e_rot", "rad", &Sample::e_rot, true);
  block("tau", "_Nm", "N m", &Sample::tau, true);
  block("rho_hat", "_Nm", "N m", &Sample::rho_hat, true);
  block("rho_lumped", "_Nm", "N m", &Sample::rho_lumped, true);
  block("rho", "_Nm", "N m", &Sample::rho, true);
  block("f_hat", "_Nm", "N m", &Sample::f_hat, true);
  block("f", "_Nm", "N m", &Sample::f, true);
  block("f_nominal", "_Nm", "N m", &Sample::f_nominal, true);
  block("r", "_rad_s", "rad/s", &Sample::r, true);
  // The four networks' weight norms: one key, the network as the axis (0 M, 1 C, 2 G, 3 F).
  scalar("w_norm_M", "w_norm", "", &Sample::w_norm_M, true);
  scalar("w_norm_C", "w_norm", "", &Sample::w_norm_C, true);
  scalar("w_norm_G", "w_norm", "", &Sample::w_norm_G, true);
  scalar("w_norm_F", "w_norm", "", &Sample::w_norm_F, true);
  for (int a = 0; a < 4; ++a) out[out.size() - 4 + static_cast<size_t>(a)].axis = a;
  xyz("f_ext", kF, "N", &Sample::f_ext_N, true);
  xyz("m_ext", kM, "N m", &Sample::m_ext_Nm, false);
  xyz("f_ext_link", kFl, "N", &Sample::f_link_N, false);
  xyz("p_ext_link", kPl, "m", &Sample::p_link_m, false);
  scalar("ext_link_body", "ext_link_body", "", &Sample::link_body, false);
  for (const char* name : {"saturated", "diverged"}) {
    Channel c;
    c.name = name;
    c.key = name;
    c.flag = name[0] == 's' ? &Sample::saturated : &Sample::diverged;
    c.scope = false;
    out.push_back(c);
  }
  return out;
}

}  // namespace armlab::sim
