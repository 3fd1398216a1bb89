// A small arithmetic expression, for model forms the user writes on the command line (e.g. the
// Hou-style F(lambda), issue 4): numbers, + - * / ^ (right-associative), unary minus,
// parentheses, and exp, log, sqrt, abs, tanh, pow(a, b). Identifiers that are not functions are
// variables; the names given to the constructor come first, in their order, and any other
// identifier becomes a parameter, numbered after them in order of first appearance.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace granflow::theory {

class ExpressionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Expression {
 public:
  // Throws ExpressionError naming the position and what was expected.
  Expression(const std::string& text, std::vector<std::string> known_variables);
  ~Expression();
  Expression(Expression&&) noexcept;
  Expression& operator=(Expression&&) noexcept;
  Expression(const Expression&);

  // All variables: the known ones, then the parameters found in the text.
  const std::vector<std::string>& variables() const { return names_; }
  std::vector<std::string> parameters() const;
  // Whether the text uses variables()[k].
  bool uses(std::size_t k) const { return k < used_.size() && used_[k]; }
  // values[k] is variables()[k].
  double operator()(const std::vector<double>& values) const;
  const std::string& text() const { return text_; }

  struct Node;

 private:
  std::string text_;
  std::vector<std::string> names_;
  std::size_t known_ = 0;
  std::vector<bool> used_;
  std::shared_ptr<const Node> root_;
};

}  // namespace granflow::theory
