// Live human input during an episode (paper F5, "online interaction"): operator messages and
// human cues that reach the model as their own labelled blocks at the next decision. Sources: a
// file or FIFO, the human provider's terminal, a task's simulated human.
#pragma once

#include <string>
#include <vector>

namespace gptpolicy::context {

struct OperatorMessage {
  std::string source = "operator";  //!< "operator", "terminal", "simulated_human"
  std::string text;
  double t_s = 0.0;  //!< when it arrived (simulated time when known, else wall time)
};

//! Polled by the episode runner before each observation; never blocks.
class OperatorChannel {
 public:
  virtual ~OperatorChannel() = default;
  //! Messages that arrived since the last poll, oldest first.
  virtual std::vector<OperatorMessage> poll() = 0;
};

}  // namespace gptpolicy::context
