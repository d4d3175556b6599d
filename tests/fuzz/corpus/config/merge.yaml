dynamics: &d {plugin: d, params: {a: [1, 2]}}
world:
  <<: *d
  plugin: forest
costs: [{plugin: c, params: {<<: {w: 1}}}]
