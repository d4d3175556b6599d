#set costs.goal.params.w=[1, {a: 2}]
dynamics: {plugin: d}
costs: [{name: goal, plugin: c}]
