#include "solid_fea/coupled/bulk_stress.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "coupling_protocol/run/run.hpp"

namespace lbfea::solid {

std::vector<BulkStressRow> bulk_stress_series(const std::vector<ParticleRow>& rows,
                                              const coupling::protocol::FlowScales& flow) {
  std::map<long, double> sum;  // step -> sum of S12 over the particles
  struct Shape {
    double D = 0.0, order = 0.0;
    long n = 0, oriented = 0;
  };
  std::map<long, Shape> shape;  // step -> sums over the closed particles
  for (const ParticleRow& r : rows) {
    sum[r.step] += r.stresslet(0, 1);
    if (r.area <= 0.0) continue;  // an open plate: no enclosed shape
    Shape& s = shape[r.step];
    s.D += r.D;
    ++s.n;
    if (r.D <= kNoLongAxis) continue;  // a sphere's inclination is its mesh's round-off
    s.order += std::cos(2.0 * r.inclination_deg * M_PI / 180.0);
    ++s.oriented;
  }
  const double mu = flow.viscosity, gammadot = flow.shear_rate;
  const double volume = double(flow.nx) * double(flow.ny) * double(flow.nz);
  std::vector<BulkStressRow> series;
  series.reserve(sum.size());
  for (const auto& [step, s12] : sum) {
    BulkStressRow b;
    b.step = step;
    b.strain = gammadot * double(step);
    b.sum_S12 = s12;
    b.sigma12 = mu * gammadot + s12 / volume;
    b.mu_r = b.sigma12 / (mu * gammadot);
    const auto it = shape.find(step);
    if (it != shape.end() && it->second.n > 0) {
      b.particles = it->second.n;
      b.mean_D = it->second.D / double(it->second.n);
      b.orientation_order =
          it->second.oriented > 0 ? it->second.order / double(it->second.oriented) : std::nan("");
    }
    series.push_back(b);
  }
  return series;
}

BlockAverage block_average(const std::vector<double>& v, int blocks) {
  BlockAverage a;
  a.samples = long(v.size());
  if (v.empty()) {
    a.mean = std::nan("");
    return a;
  }
  double total = 0.0;
  for (double x : v) total += x;
  a.mean = total / double(v.size());
  a.blocks = int(std::min<std::size_t>(std::size_t(std::max(blocks, 1)), v.size()));
  if (a.blocks < 2) {
    a.standard_error = std::nan("");
    return a;
  }
  // Equal blocks of floor(n / blocks) rows; the remainder (at the start) is left out of the error.
  const std::size_t len = v.size() / std::size_t(a.blocks), skip = v.size() - len * a.blocks;
  std::vector<double> means(std::size_t(a.blocks), 0.0);
  for (std::size_t k = 0; k < means.size(); ++k) {
    for (std::size_t j = 0; j < len; ++j) means[k] += v[skip + k * len + j];
    means[k] /= double(len);
  }
  double m = 0.0, var = 0.0;
  for (double x : means) m += x / double(means.size());
  for (double x : means) var += (x - m) * (x - m);
  var /= double(means.size() - 1);
  a.standard_error = std::sqrt(var / double(means.size()));
  return a;
}

void write_bulk_stress_csv(const std::filesystem::path& file,
                           const std::vector<BulkStressRow>& series) {
  std::string text = "step,strain,sum_S12,sigma12,mu_r,mean_taylor_D,orientation_order\n";
  char buf[320];
  for (const BulkStressRow& b : series) {
    std::snprintf(buf, sizeof buf, "%ld,%.8g,%.10g,%.10g,%.10g,%.8g,%.8g\n", b.step, b.strain,
                  b.sum_S12, b.sigma12, b.mu_r, b.mean_D, b.orientation_order);
    text += buf;
  }
  coupling::write_file_atomically(file, text);
}

nlohmann::json bulk_stress_report(const std::vector<BulkStressRow>& series, long from,
                                  const coupling::protocol::FlowScales& flow) {
  std::vector<double> mu_r, sigma, D, order;
  for (const BulkStressRow& b : series)
    if (b.step >= from) {
      mu_r.push_back(b.mu_r);
      sigma.push_back(b.sigma12);
      D.push_back(b.mean_D);
      order.push_back(b.orientation_order);
    }
  const BlockAverage m = block_average(mu_r, kBlocks), s = block_average(sigma, kBlocks);
  const BlockAverage d = block_average(D, kBlocks), o = block_average(order, kBlocks);
  const double block_strain =
      m.blocks > 0 && series.size() > 1
          ? flow.shear_rate * double(series[1].step - series[0].step) * double(m.samples / m.blocks)
          : 0.0;
  return {{"mu_r", m.mean},
          {"mu_r_standard_error", m.standard_error},
          {"sigma12", s.mean},
          {"sigma12_standard_error", s.standard_error},
          {"mean_taylor_D", d.mean},
          {"mean_taylor_D_standard_error", d.standard_error},
          {"orientation_order", o.mean},
          {"orientation_order_standard_error", o.standard_error},
          {"blocks", m.blocks},
          {"samples", m.samples},
          {"block_strain", block_strain},
          {"from_step", from},
          {"volume", double(flow.nx) * double(flow.ny) * double(flow.nz)},
          {"definition",
           "mu_r = 1 + sum_p S12_p / (mu gammadot V), S the stresslet (3.4), V the box volume; "
           "mean over the window, standard error of " +
               std::to_string(kBlocks) + " block means"}};
}

}  // namespace lbfea::solid
