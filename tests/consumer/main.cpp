// SPDX-License-Identifier: BSD-3-Clause
// Downstream use: build the synthetic model, pose a body, check the template comes back at rest.
#include <smplcap/body/smpl.h>
#include <smplcap/body/synthetic.h>
#include <smplcap/core/version.h>
#include <torch/torch.h>

#include <iostream>

int main() {
  smplcap::body::SMPL body(smplcap::body::make_synthetic_model(), 10, torch::kDouble);
  auto rest = body.forward({});
  double err = (rest.vertices[0] - body.v_template()).abs().max().item<double>();
  auto posed = body.forward({torch::zeros({2, 10}, torch::kDouble), torch::full({2, 69}, 0.1, torch::kDouble)});
  std::cout << "smplcap " << smplcap::version() << ": " << posed.vertices.size(1) << " vertices, rest error "
            << err << "\n";
  if (err > 1e-12 || posed.joints.size(0) != 2) return 1;
  std::cout << "consumer ok\n";
  return 0;
}
