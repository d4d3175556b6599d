dynamics: {plugin: d}
costs: [{plugin: c}]
mission: {goals: [[1, 2, 3]], start: [0, 0, .inf]}
