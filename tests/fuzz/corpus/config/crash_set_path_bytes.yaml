#set costs.goal.params.STÏÌŠ‘‹–“e_errorw=[0, {a: 2}]
dynamics: {plugin: d}
costs: [{name: goal, plugin: c}]
