// A plan by fitted value iteration along the horizon, for the planner (agents/planner.h) to
// start from. Sampled sequences search the space of whole action sequences, where one good
// plan (heat the slab in the cheap night, let it carry the zone by day) is a narrow target;
// dynamic programming searches over states instead, which is how the plants' oracles find
// it. This is a cheap version of that on any model: backwards from the horizon's end, at
// each step the states the planner's sampled rollouts visited there are valued by the best
// of a grid of actions (the step's reward, by the model, plus the next step's value), and a
// quadratic in the components the actions drive is fitted to them by ridge least squares;
// then, from the state now, each step's action is the grid's best by that value.
#pragma once

#include <vector>

#include <Eigen/Dense>

#include "agents/action.h"
#include "agents/planner.h"
#include "agents/plant_model.h"

namespace tcrl::agents {

// The actions in the grid (every discrete choice with each combination of levels per
// continuous value, or with the box's middle and each value at either end when those
// combinations are more than 64): a plan predicts visited rows times that many at once.
int value_grid_size(const ActionSpace& space, int levels);

// visited[k] (rows of model.obs_dim() values): states the rollouts were in at the start of
// step k, for k = 1 .. request.horizon - 1 (visited[0] is unused). levels: values per
// continuous dimension in the action grid (at least 2; the box's ends and evenly between).
// Returns request.horizon actions.
std::vector<Action> value_sequence(const PlanningModel& model, const PlanRequest& request, const ActionSpace& space,
                                   const std::vector<Eigen::MatrixXd>& visited, int levels);

}  // namespace tcrl::agents
