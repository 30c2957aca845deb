// SPDX-License-Identifier: BSD-3-Clause
// Consumer of the installed parakin::io: the example model through model-file text and back.
#include <cstdio>

#include <parakin/io/model_file.hpp>
#include <parakin/model/builtin.hpp>

int main() {
  const parakin::Model<double> model = parakin::example_model();
  const std::string text = parakin::format_model(model);
  const parakin::Model<double> back = parakin::parse_model(text, "consumer");
  if (back.name != model.name || parakin::format_model(back) != text) {
    std::printf("parakin consumer io: FAILED\n");
    return 1;
  }
  std::printf("parakin consumer io: ok\n");
  return 0;
}
