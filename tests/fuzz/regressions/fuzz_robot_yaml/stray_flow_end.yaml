, 2]}, inertia: 3, limits: {q_min: [0.4,3,4,5]]}}
