#include "theory/expression.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>

namespace granflow::theory {

struct Expression::Node {
  enum class Kind { number, variable, add, sub, mul, div, pow, neg, call } kind;
  double number = 0;
  std::size_t variable = 0;
  double (*function)(double) = nullptr;  // one-argument calls
  std::shared_ptr<const Node> a, b;

  double eval(const std::vector<double>& v) const {
    switch (kind) {
      case Kind::number:
        return number;
      case Kind::variable:
        return v[variable];
      case Kind::add:
        return a->eval(v) + b->eval(v);
      case Kind::sub:
        return a->eval(v) - b->eval(v);
      case Kind::mul:
        return a->eval(v) * b->eval(v);
      case Kind::div:
        return a->eval(v) / b->eval(v);
      case Kind::pow:
        return std::pow(a->eval(v), b->eval(v));
      case Kind::neg:
        return -a->eval(v);
      case Kind::call:
        return function(a->eval(v));
    }
    return NAN;
  }
};

namespace {

using NodePtr = std::shared_ptr<const Expression::Node>;
using Kind = Expression::Node::Kind;

NodePtr make(Kind k, NodePtr a = nullptr, NodePtr b = nullptr) {
  auto n = std::make_shared<Expression::Node>();
  n->kind = k;
  n->a = std::move(a);
  n->b = std::move(b);
  return n;
}

double fn_exp(double x) {
  return std::exp(x);
}
double fn_log(double x) {
  return std::log(x);
}
double fn_sqrt(double x) {
  return std::sqrt(x);
}
double fn_abs(double x) {
  return std::abs(x);
}
double fn_tanh(double x) {
  return std::tanh(x);
}

double (*one_argument(const std::string& name))(double) {
  if (name == "exp") return fn_exp;
  if (name == "log") return fn_log;
  if (name == "sqrt") return fn_sqrt;
  if (name == "abs") return fn_abs;
  if (name == "tanh") return fn_tanh;
  return nullptr;
}

// Recursive descent over the grammar in expression.hpp.
class Parser {
 public:
  Parser(const std::string& t, std::vector<std::string>& names, std::vector<bool>& used)
      : t_(t), names_(names), used_(used) {}

  NodePtr parse() {
    NodePtr e = sum();
    skip();
    if (i_ < t_.size()) fail("an operator or the end");
    return e;
  }

 private:
  [[noreturn]] void fail(const std::string& expected) const {
    throw ExpressionError("in '" + t_ + "' at position " + std::to_string(i_ + 1) + ": expected " +
                          expected + (i_ < t_.size() ? ", found '" + t_.substr(i_, 1) + "'" : ""));
  }
  void skip() {
    while (i_ < t_.size() && std::isspace(static_cast<unsigned char>(t_[i_]))) ++i_;
  }
  bool eat(char c) {
    skip();
    if (i_ < t_.size() && t_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }
  NodePtr sum() {
    NodePtr e = product();
    for (;;) {
      if (eat('+')) {
        e = make(Kind::add, e, product());
      } else if (eat('-')) {
        e = make(Kind::sub, e, product());
      } else {
        return e;
      }
    }
  }
  NodePtr product() {
    NodePtr e = unary();
    for (;;) {
      if (eat('*')) {
        e = make(Kind::mul, e, unary());
      } else if (eat('/')) {
        e = make(Kind::div, e, unary());
      } else {
        return e;
      }
    }
  }
  NodePtr unary() {
    if (eat('-')) return make(Kind::neg, unary());
    if (eat('+')) return unary();
    return power();
  }
  NodePtr power() {
    NodePtr base = primary();
    if (eat('^')) return make(Kind::pow, base, unary());  // right-associative, binds -x^2 as -(x^2)
    return base;
  }
  NodePtr primary() {
    skip();
    if (i_ >= t_.size()) fail("a number, a name or '('");
    const char c = t_[i_];
    if (eat('(')) {
      NodePtr e = sum();
      if (!eat(')')) fail("')'");
      return e;
    }
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') {
      const char* start = t_.c_str() + i_;
      char* end = nullptr;
      const double v = std::strtod(start, &end);
      if (end == start) fail("a number");
      i_ += static_cast<std::size_t>(end - start);
      auto n = std::make_shared<Expression::Node>();
      n->kind = Kind::number;
      n->number = v;
      return n;
    }
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      const std::size_t s = i_;
      while (i_ < t_.size() && (std::isalnum(static_cast<unsigned char>(t_[i_])) || t_[i_] == '_'))
        ++i_;
      const std::string name = t_.substr(s, i_ - s);
      if (name == "pow") {
        if (!eat('(')) fail("'(' after pow");
        NodePtr a = sum();
        if (!eat(',')) fail("',' in pow(a, b)");
        NodePtr b = sum();
        if (!eat(')')) fail("')'");
        return make(Kind::pow, a, b);
      }
      if (auto* f = one_argument(name)) {
        if (!eat('(')) fail("'(' after " + name);
        auto n = std::make_shared<Expression::Node>();
        n->kind = Kind::call;
        n->function = f;
        n->a = sum();
        if (!eat(')')) fail("')'");
        return n;
      }
      auto it = std::find(names_.begin(), names_.end(), name);
      if (it == names_.end()) it = names_.insert(names_.end(), name);
      auto n = std::make_shared<Expression::Node>();
      n->kind = Kind::variable;
      n->variable = static_cast<std::size_t>(it - names_.begin());
      if (used_.size() < names_.size()) used_.resize(names_.size(), false);
      used_[n->variable] = true;
      return n;
    }
    fail("a number, a name or '('");
  }

  const std::string& t_;
  std::vector<std::string>& names_;
  std::vector<bool>& used_;
  std::size_t i_ = 0;
};

}  // namespace

Expression::Expression(const std::string& text, std::vector<std::string> known)
    : text_(text), names_(std::move(known)) {
  known_ = names_.size();
  used_.assign(names_.size(), false);
  root_ = Parser(text_, names_, used_).parse();
}
Expression::~Expression() = default;
Expression::Expression(Expression&&) noexcept = default;
Expression& Expression::operator=(Expression&&) noexcept = default;
Expression::Expression(const Expression&) = default;

std::vector<std::string> Expression::parameters() const {
  return {names_.begin() + static_cast<std::ptrdiff_t>(known_), names_.end()};
}

double Expression::operator()(const std::vector<double>& values) const {
  if (values.size() != names_.size())
    throw ExpressionError("'" + text_ + "' needs " + std::to_string(names_.size()) +
                          " values, got " + std::to_string(values.size()));
  return root_->eval(values);
}

}  // namespace granflow::theory
