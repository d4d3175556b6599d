#set costs.0.weight=2
base: &b {plugin: d, params: {x: 1}}
