#!/bin/sh
# Regenerates the bad-input YAML files of tests/config (one error each).
# Run from this folder: sh make_errors.sh
printf 'dynamics:\n  plugin: double_integrator\ncosts:\n  - plugin: quadratic_goal\ncontroler:\n  rollouts: 10\n' > unknown_top_key.yaml
printf 'dynamics:\n  plugin: double_integrator\ncosts:\n  - plugin: quadratic_goal\ncontroller:\n  rollouts: 10\n  horizon: 20\n  rollouts: 30\n' > duplicate_key.yaml
printf 'dynamics:\n  plugin: double_integrator\ncosts:\n  - plugin: quadratic_goal\ncontroller:\n  dt: abc\n' > wrong_type.yaml
printf 'dynamics:\n  plugin: double_integrator\ncosts:\n  - plugin: quadratic_goal\ncontroller:\n  dt: 0\n' > out_of_range.yaml
printf 'costs:\n  - plugin: quadratic_goal\ncontroller:\n  rollouts: 10\n' > missing_dynamics.yaml
printf 'dynamics:\n  params: {nx: 2}\ncosts:\n  - plugin: quadratic_goal\n' > missing_plugin.yaml
printf 'dynamics:\n  plugin: double_integrator\ncosts:\n  - plugin: quadratic_goal\n    weigth: 2\n' > unknown_cost_key.yaml
printf 'dynamics:\n  plugin: double_integrator\ncosts:\n  - plugin: quadratic_goal\n  - plugin: quadratic_goal\n' > duplicate_cost_name.yaml
printf 'dynamics:\n  plugin: "double_integrator\ncosts:\n  - plugin: quadratic_goal\n' > unterminated_quote.yaml
printf 'dynamics:\n  plugin: double_integrator\ncosts:\n  - plugin: quadratic_goal\nrun:\n  output: "out\n' > unterminated_quote_eof.yaml
printf 'dynamics:\n  plugin: double_integrator\ncosts: [{plugin: quadratic_goal}\n' > syntax_flow.yaml
printf 'dynamics:\n  plugin: double_integrator\n   extra: 1\ncosts:\n  - plugin: quadratic_goal\n' > syntax_indent.yaml
printf 'dynamics:\n  plugin: double_integrator\ncosts:\n  - plugin: quadratic_goal\nmission:\n  goals: [[1, 2, 3], [4, 5]]\n' > goal_size.yaml
printf 'dynamics:\n  plugin: double_integrator\ncosts:\n  - plugin: quadratic_goal\nmission:\n  start: [1, 2, 3]\n' > mission_no_goals.yaml
printf 'dynamics:\n  plugin: double_integrator\ncosts: []\n' > empty_costs.yaml
printf 'dynamics:\n  plugin: double_integrator\ncosts:\n  - plugin: quadratic_goal\ncontroller:\n  rollouts: 2.5\n' > int_expected.yaml
printf 'dynamics:\n  plugin: double_integrator\ncosts:\n  - plugin: quadratic_goal\ncontroller:\n  backend: gpu\n' > bad_choice.yaml
printf 'dynamics:\n  plugin: double_integrator\ncosts:\n  - plugin: quadratic_goal\nplugin_paths: [does_not_exist]\n' > missing_plugin_path.yaml
printf -- '- dynamics\n- costs\n' > not_a_mapping.yaml
printf 'dynamics:\n  plugin: double_integrator\ncosts:\n  - plugin: quadratic_goal\n---\ndynamics:\n  plugin: x\n' > two_documents.yaml
printf '' > empty.yaml
